// Shared tracking test helpers: the paper's stereo rig with lens distortion and a slight rotation.
#pragma once

#include <Eigen/Geometry>

#include "tracking/stereo_rig.h"

namespace facecap {

inline StereoRig DistortedRig() {
  StereoRig rig = StereoRig::PaperDefault();
  rig.left.distortion << -0.12, 0.05, 0.001, -0.0005, 0.0;
  rig.right.distortion << -0.10, 0.04, -0.0008, 0.0003, 0.0;
  rig.r = Eigen::AngleAxisd(0.03, Eigen::Vector3d(0.2, 1, 0.1).normalized()).toRotationMatrix();
  return rig;
}

}  // namespace facecap
