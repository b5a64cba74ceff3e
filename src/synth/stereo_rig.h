// A calibrated stereo rig of ideal pinhole cameras (method.md §0): the camera model the synthetic
// performer renders with and the tracking can triangulate with.
//
// Frames: OpenCV camera frame (x right, y down, z forward), millimetres. World = the left
// (reference) camera's frame, so left.cam_from_world is the identity. Pixel convention: OpenCV's,
// the centre of pixel (i, j) is at (u, v) = (i, j); pixel i covers [i − ½, i + ½).
// Projection: (u, v, 1)ᵀ ∝ K [R | T] X with K = [fx 0 cx; 0 fy cy; 0 0 1], R, T = cam_from_world.
// Lens distortion (k1 k2 p1 p2 k3, OpenCV's model and order) is applied to the rendered images
// afterwards (synth/performer.h); the renderer itself projects through the pinhole.
#pragma once

#include "tracking/stereo_rig.h"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <string>

namespace facecap {

struct PinholeCamera {
  int width = 640;
  int height = 480;
  double fx = 770.0;
  double fy = 770.0;
  double cx = 319.5;
  double cy = 239.5;
  std::array<double, 5> distortion{};  // k1 k2 p1 p2 k3 (OpenCV): what the lens adds to the pinhole
  Eigen::Isometry3d cam_from_world = Eigen::Isometry3d::Identity();

  Eigen::Matrix3d K() const;
  // P = K [R | T] (3 × 4).
  Eigen::Matrix<double, 3, 4> ProjectionMatrix() const;
  // Camera centre in the world frame.
  Eigen::Vector3d CentreInWorld() const { return cam_from_world.inverse().translation(); }
  // Pixel of a point in the camera frame (z > 0 expected; no check).
  Eigen::Vector2d ProjectFromCamera(const Eigen::Vector3d& point_in_cam) const {
    return {fx * point_in_cam.x() / point_in_cam.z() + cx, fy * point_in_cam.y() / point_in_cam.z() + cy};
  }
  Eigen::Vector2d Project(const Eigen::Vector3d& point_in_world) const {
    return ProjectFromCamera(cam_from_world * point_in_world);
  }
  // Direction (z = 1) in the camera frame of the ray through pixel (u, v).
  Eigen::Vector3d RayInCamera(double u, double v) const { return {(u - cx) / fx, (v - cy) / fy, 1.0}; }
  bool distorted() const {
    for (double d : distortion)
      if (d != 0.0) return true;
    return false;
  }
  // The pixel at which the lens shows what the pinhole puts at `uv` (OpenCV's model).
  Eigen::Vector2d Distort(const Eigen::Vector2d& uv) const;
  bool InImage(const Eigen::Vector2d& uv) const {
    return uv.x() >= -0.5 && uv.y() >= -0.5 && uv.x() < width - 0.5 && uv.y() < height - 0.5;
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
