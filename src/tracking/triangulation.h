// Two-view triangulation (method.md §5.4): undistort, linear (DLT) estimate, then refine by
// minimising the reprojection error in both images; the per-point residual is reported.
// Closed-form maths only; the tracker decides what to do with a bad point.
#pragma once

#include <Eigen/Core>

#include "tracking/stereo_rig.h"

namespace facecap {

struct TriangulatedPoint {
  Eigen::Vector3d point_in_world = Eigen::Vector3d::Zero();  // mm, left camera frame
  double reprojection_px = 0.0;                              // RMS over the two views after refinement
  bool valid = false;  // false for rays (nearly) parallel or a point behind a camera
};

// Pixels in facecap's convention (pixel centres at integer + 0.5).
TriangulatedPoint Triangulate(const StereoRig& rig, const Eigen::Vector2d& left_px, const Eigen::Vector2d& right_px,
                              bool refine = true);

}  // namespace facecap
