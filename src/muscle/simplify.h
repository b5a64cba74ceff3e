// A coarser triangulation of a dense skin for drawing it where every triangle costs: OpenGL in
// software (Mesa's llvmpipe) does its vertex work and triangle setup on the CPU, and the default
// head's 28,000 triangles held the live viewport near 13 ms a frame on two cores.
//
// The reduced mesh keeps a subset of the original vertices at their own indices, so a deformed
// face is drawn coarse by picking those columns of its positions (and of its normals, computed
// on the full mesh, which keeps the shading of the full surface): nothing about the forward
// model, the markers or picking changes.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace facecap {

struct DisplayMesh {
  std::vector<int> vertices;               // kept vertices of the full mesh, ascending
  std::vector<Eigen::Vector3i> triangles;  // corners index `vertices` (not the full mesh)
};

// Quadric-error edge collapses (OpenMesh's decimater: ModQuadricT for the order, ModNormalFlippingT
// to refuse a collapse that turns a triangle by more than `max_normal_deviation_deg`) down to
// about `target_triangles`; collapses move no vertex, so every kept vertex keeps its position.
// A mesh already at or below the target comes back whole (every vertex, the same triangles).
// About a second for the default head: callers with a user waiting build it off their thread.
// Throws InputError for a target below 4, a corner outside `positions`, or a triangulation
// OpenMesh cannot hold (a non-manifold edge).
// Vertices listed in `keep` (e.g. those the markers sit on) are never removed, so what is drawn
// on them lies on the reduced surface too; entries outside the mesh throw.
DisplayMesh SimplifyForDisplay(const Eigen::Matrix3Xd& positions, const std::vector<Eigen::Vector3i>& triangles,
                               int target_triangles, const std::vector<int>& keep = {},
                               double max_normal_deviation_deg = 25.0);

}  // namespace facecap
