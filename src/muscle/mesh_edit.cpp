#include "muscle/mesh_edit.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

namespace facecap {

std::vector<Eigen::Vector3d> MuscleHandles(const Muscle& muscle) {
  if (muscle.type == MuscleType::kLinear) return {muscle.origin, muscle.insertion};
  std::vector<Eigen::Vector3d> handles = {muscle.centre};
  for (int a = 0; a < 3; ++a) {
    handles.push_back(muscle.centre + muscle.semi_axes[a] * muscle.axes.row(a).transpose());
  }
  return handles;
}

void MoveMuscleHandle(Muscle* muscle, int handle, const Eigen::Vector3d& position) {
  if (muscle->type == MuscleType::kLinear) {
    (handle == 0 ? muscle->origin : muscle->insertion) = position;
    return;
  }
  if (handle == 0) {
    muscle->centre = position;
    return;
  }
  const int a = std::clamp(handle - 1, 0, 2);
  const double floor = 0.01 * muscle->semi_axes.mean();
  muscle->semi_axes[a] = std::max(floor, std::abs((position - muscle->centre).dot(muscle->axes.row(a).transpose())));
}

// Möller–Trumbore against every triangle: a brute-force loop (≈28 k triangles for the default
// head, well under a millisecond) keeps the picking exact on the deformed mesh without a BVH
// that would need rebuilding every frame.
bool IntersectMesh(const Eigen::Matrix3Xd& positions, const std::vector<Eigen::Vector3i>& triangles,
                   const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, Eigen::Vector3d* hit, int* vertex) {
  double best = std::numeric_limits<double>::infinity();
  int best_triangle = -1;
  for (size_t t = 0; t < triangles.size(); ++t) {
    const Eigen::Vector3d a = positions.col(triangles[t][0]);
    const Eigen::Vector3d e1 = positions.col(triangles[t][1]) - a;
    const Eigen::Vector3d e2 = positions.col(triangles[t][2]) - a;
    const Eigen::Vector3d p = direction.cross(e2);
    const double det = e1.dot(p);
    if (std::abs(det) < 1e-14) continue;
    const double inv = 1.0 / det;
    const Eigen::Vector3d s = origin - a;
    const double u = s.dot(p) * inv;
    if (u < 0.0 || u > 1.0) continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = direction.dot(q) * inv;
    if (v < 0.0 || u + v > 1.0) continue;
    const double dist = e2.dot(q) * inv;
    if (dist > 0.0 && dist < best) {
      best = dist;
      best_triangle = static_cast<int>(t);
    }
  }
  if (best_triangle < 0) return false;
  const Eigen::Vector3d point = origin + best * direction;
  if (hit) *hit = point;
  if (vertex) {
    int nearest = triangles[best_triangle][0];
    for (int k = 1; k < 3; ++k) {
      const int c = triangles[best_triangle][k];
      if ((positions.col(c) - point).squaredNorm() < (positions.col(nearest) - point).squaredNorm()) {
        nearest = c;
      }
    }
    *vertex = nearest;
  }
  return true;
}

}  // namespace facecap
