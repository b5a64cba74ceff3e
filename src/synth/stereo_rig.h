// The virtual stereo rig the synthetic performer is filmed by (method.md §0). Its cameras are
// the calibration's camera model (tracking/stereo_rig.h: K with OpenCV's principal point,
// OpenCV's lens model, facecap's pixels with centres at integer + 0.5), placed in the world.
//
// Frames: OpenCV camera frame (x right, y down, z forward), millimetres. World = the left
// (reference) camera's frame, so left.cam_from_world is the identity. The renderer draws through
// the pinhole (synth/renderer.h); the lens's distortion is applied to the drawn images afterwards
// (synth/performer.h), and to the truth's pixels with `Distort`.
#pragma once

#include "tracking/stereo_rig.h"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <string>

namespace facecap {

struct PinholeCamera : CameraIntrinsics {
  Eigen::Isometry3d cam_from_world = Eigen::Isometry3d::Identity();

  // Camera centre in the world frame.
  Eigen::Vector3d CentreInWorld() const { return cam_from_world.inverse().translation(); }
  // Pixel of a world point through the pinhole (the lens left out; z > 0 expected, no check).
  Eigen::Vector2d ProjectFromWorld(const Eigen::Vector3d& point_in_world) const {
    return ProjectPinhole(cam_from_world * point_in_world);
  }
};

struct StereoRigOptions {
  int width = 640;
  int height = 480;
  // The paper's cameras: a 4.3 mm lens on a 640×480 sensor, f ≈ 770 px.
  double focal_px = 770.0;
  double baseline_mm = 150.0;
  // true: the right camera sits `baseline_mm` below the left one (the paper's vertical rig; the
  // left camera is the top one); false: `baseline_mm` to the left camera's right (+x).
  bool vertical = true;
  // Inward toe-in of each camera toward the rig's midline at `converge_mm` (0 = parallel).
  double converge_mm = 0.0;
  // Both lenses' distortion, k1 k2 p1 p2 k3 (OpenCV's model; a webcam's wide lens has k1 ≈ −0.2).
  std::array<double, 5> distortion{};

  // Throws InputError on a non-positive size, focal length or baseline.
  void Check() const;
};

struct VirtualStereoRig {
  PinholeCamera left;
  PinholeCamera right;

  // Distance between the camera centres (mm).
  double Baseline() const { return (right.CentreInWorld() - left.CentreInWorld()).norm(); }
  // Mid-point of the camera centres (world).
  Eigen::Vector3d Midpoint() const { return 0.5 * (left.CentreInWorld() + right.CentreInWorld()); }
  // right_from_left = right.cam_from_world (world = left camera).
  Eigen::Isometry3d RightFromLeft() const { return right.cam_from_world * left.cam_from_world.inverse(); }
};

VirtualStereoRig MakeStereoRig(const StereoRigOptions& options = {});

// The virtual rig as a calibration (tracking/stereo_rig.h), exactly: what a perfect calibration
// of these cameras would give, written beside synthetic sessions.
StereoRig CalibrationOf(const VirtualStereoRig& rig);

}  // namespace facecap
