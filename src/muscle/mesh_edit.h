// Editing and picking geometry of a face mesh and its muscles, without a window: a muscle's
// handles and how dragging one changes the muscle, and the ray cast that finds the surface under
// a cursor (the GUI's viewport and muscle editor use them; render/face_viewport.h).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "muscle/muscle.h"

namespace facecap {

// A muscle's handles: linear — 0 origin, 1 insertion; ellipsoid — 0 centre, 1..3 the tips of its
// u, v, w semi-axes.
std::vector<Eigen::Vector3d> MuscleHandles(const Muscle& muscle);
// Moves handle `handle` of `muscle` to `position`: origin, insertion and centre move; an axis tip
// sets that semi-axis to the tip's distance along its axis (at least 1 % of the others' mean).
void MoveMuscleHandle(Muscle* muscle, int handle, const Eigen::Vector3d& position);

// Nearest intersection of the ray origin + t·direction (t > 0) with the mesh (positions 3 × V);
// false when it misses. `vertex` is the hit triangle's corner nearest the hit point.
bool IntersectMesh(const Eigen::Matrix3Xd& positions, const std::vector<Eigen::Vector3i>& triangles,
                   const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, Eigen::Vector3d* hit, int* vertex);

}  // namespace facecap
