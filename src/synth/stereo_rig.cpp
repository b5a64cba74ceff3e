#include "synth/stereo_rig.h"

#include <cmath>
#include <string>

#include "util/error.h"

namespace facecap {

void StereoRigOptions::Check() const {
  if (width <= 0 || height <= 0 || width % 2 != 0) {
    throw InputError("stereo rig: image size " + std::to_string(width) + "x" + std::to_string(height) +
                     " must be positive with an even width (YUYV)");
  }
  if (!(focal_px > 0.0) || !std::isfinite(focal_px)) {
    throw InputError("stereo rig: focal length must be > 0 px");
  }
  if (!(baseline_mm > 0.0) || !std::isfinite(baseline_mm)) {
    throw InputError("stereo rig: baseline must be > 0 mm");
  }
  for (double d : distortion) {
    if (!(std::abs(d) <= 1.0)) throw InputError("stereo rig: distortion coefficients must lie in [-1, 1]");
  }
  if (!(converge_mm >= 0.0) || !std::isfinite(converge_mm)) {
    throw InputError("stereo rig: convergence distance must be >= 0 mm (0 = parallel)");
  }
}

VirtualStereoRig MakeStereoRig(const StereoRigOptions& options) {
  options.Check();
  VirtualStereoRig rig;
  for (PinholeCamera* cam : {&rig.left, &rig.right}) {
    cam->width = options.width;
    cam->height = options.height;
    // The principal point at the image's centre: facecap's (w/2, h/2), OpenCV's half a pixel less.
    cam->k << options.focal_px, 0.0, 0.5 * (options.width - 1), 0.0, options.focal_px, 0.5 * (options.height - 1), 0.0,
        0.0, 1.0;
    for (int i = 0; i < 5; ++i) cam->distortion[i] = options.distortion[static_cast<size_t>(i)];
  }
  // Right camera centre in the world (= left camera) frame.
  const Eigen::Vector3d offset = options.vertical ? Eigen::Vector3d(0.0, options.baseline_mm, 0.0)
                                                  : Eigen::Vector3d(options.baseline_mm, 0.0, 0.0);
  Eigen::Matrix3d world_from_left = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d world_from_right = Eigen::Matrix3d::Identity();
  if (options.converge_mm > 0.0) {
    // Each camera turns by half the vergence angle about the axis perpendicular to the baseline.
    const double half = std::atan2(0.5 * options.baseline_mm, options.converge_mm);
    const Eigen::Vector3d axis = options.vertical ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
    // Rx(a) turns +z toward −y and Ry(a) turns +z toward +x: the top (left) camera of a vertical
    // rig looks down (+y) with −half, the left camera of a horizontal rig looks right with +half.
    const double sign = options.vertical ? -1.0 : 1.0;
    world_from_left = Eigen::AngleAxisd(sign * half, axis).toRotationMatrix();
    world_from_right = Eigen::AngleAxisd(-sign * half, axis).toRotationMatrix();
    // Re-express everything in the turned left camera's frame (world = left camera).
    const Eigen::Matrix3d left_from_world0 = world_from_left.transpose();
    world_from_right = left_from_world0 * world_from_right;
    world_from_left = Eigen::Matrix3d::Identity();
    Eigen::Isometry3d world_from_right_iso = Eigen::Isometry3d::Identity();
    world_from_right_iso.linear() = world_from_right;
    world_from_right_iso.translation() = left_from_world0 * offset;
    rig.right.cam_from_world = world_from_right_iso.inverse();
    return rig;
  }
  Eigen::Isometry3d world_from_right_iso = Eigen::Isometry3d::Identity();
  world_from_right_iso.translation() = offset;
  rig.right.cam_from_world = world_from_right_iso.inverse();
  return rig;
}

StereoRig CalibrationOf(const VirtualStereoRig& rig) {
  StereoRig out;
  out.left = rig.left;  // the cameras' model is the calibration's
  out.right = rig.right;
  // The world is the left camera's frame only if left.cam_from_world is the identity; express
  // the pair relative to the left camera either way.
  const Eigen::Isometry3d right_from_left = rig.RightFromLeft();
  out.r = right_from_left.linear();
  out.t = right_from_left.translation();
  return out;
}

}  // namespace facecap
