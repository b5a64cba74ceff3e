// The forward model of method.md §4: neutral positions → jaw hinge → sum of muscle displacements
// evaluated at the jaw-rotated positions → deformed positions and normals; plus the exact
// per-DOF Jacobian columns the inverse kinematics needs.
//
//   p = p_θ + Σ_m k_m · δ_m(p_θ),   p_θ = r + Rot(a, w·θ)(p₀ − r)
//   ∂p/∂k_m = δ_m(p_θ)                                   (exact: linear in k)
//   ∂p/∂θ   = (I + Σ_m k_m ∂δ_m/∂p |p_θ) · w · a × (p_θ − r)   (exact; method.md gives its
//                                                             first term, the paper's Eq. 15)
// Gaze moves only the eyeballs (EyeFromNeutral).
//
// Each muscle precomputes the vertices it can ever reach (over the whole jaw range), so a frame
// costs the size of the muscles' zones, not vertices × muscles.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "muscle/face_model.h"

namespace facecap {

class FaceDeformer {
 public:
  // Keeps a pointer to `face` (not owned; it must outlive the deformer). Call Rebuild() after
  // editing the face's muscles, jaw or mesh.
  explicit FaceDeformer(const FaceModel* face);
  void Rebuild();
  // After editing only these muscles' parameters (same muscle count, mesh and jaw): re-prepares
  // just them, as Rebuild would (the editor calls this on every drag step).
  void RebuildMuscles(const std::vector<int>& muscles);

  const FaceModel& face() const { return *face_; }

  // Deformed positions of every vertex (3 × V). DOFs are clamped into their bounds first.
  // Not thread-safe (uses an internal workspace): use one deformer per thread.
  void Deform(const Eigen::VectorXd& dofs, Eigen::Matrix3Xd* positions) const;

  // One vertex, for the IK (same result as Deform's column v).
  Eigen::Vector3d DeformVertex(const Eigen::VectorXd& dofs, int v) const;

  // Exact ∂p_v/∂dofs (3 × DofCount) at `dofs` (clamped). Gaze columns are zero for the skin.
  Eigen::Matrix3Xd VertexJacobian(const Eigen::VectorXd& dofs, int v) const;

  // The IK's hot path: positions (3 × n) of `vertices` and, when `jacobian` is given, their
  // exact Jacobian (3n × DofCount, rows 3i..3i+2 for vertices[i]). `dofs` must already lie
  // within the bounds (not clamped here); no allocation once the outputs have their size.
  void EvaluateVertices(const Eigen::VectorXd& dofs, const std::vector<int>& vertices, Eigen::Matrix3Xd* positions,
                        Eigen::MatrixXd* jacobian) const;

  // Jaw-rotated neutral position of vertex v for angle θ (radians).
  Eigen::Vector3d JawRotated(int v, double theta) const;

  // Vertices muscle m can move at some jaw angle in range (sorted).
  const std::vector<int>& MuscleCandidates(int m) const { return candidates_[m]; }
  // DOFs that can move vertex v: muscles whose candidate set holds it, and the jaw if w > 0.
  std::vector<int> VertexDofs(int v) const;

  // Rigid motion of eye `eye` for the gaze in `dofs`: yaw > 0 looks toward +x, pitch > 0 up.
  Eigen::Isometry3d EyeFromNeutral(const Eigen::VectorXd& dofs, int eye) const;

 private:
  std::vector<int> ReachableVertices(int muscle) const;  // sorted
  void IndexVertexMuscles();                             // the per-vertex muscle lists from candidates_

  const FaceModel* face_;
  std::vector<PreparedMuscle> prepared_;
  std::vector<std::vector<int>> candidates_;
  std::vector<int> jaw_vertices_;         // vertices with jaw weight > 0
  std::vector<int> vertex_muscle_start_;  // CSR: muscles that can reach each vertex
  std::vector<int> vertex_muscles_;
  mutable Eigen::Matrix3Xd jaw_rotated_;  // workspace
};

// Reference implementation for tests and the benchmark baseline: every vertex against every
// muscle through UnitDisplacement, no precomputation.
void DeformNaive(const FaceModel& face, const Eigen::VectorXd& dofs, Eigen::Matrix3Xd* positions);

// The eyeballs' rotation (model axes) for the gaze in `dofs` (clamped): yaw about +y, then pitch
// about −x, so that yaw > 0 looks toward +x and pitch > 0 up. Identity for a face without gaze.
Eigen::Matrix3d GazeRotation(const FaceModel& face, const Eigen::VectorXd& dofs);

// Area-weighted vertex normals (unit; zero for isolated vertices).
void ComputeVertexNormals(const Eigen::Matrix3Xd& positions, const std::vector<Eigen::Vector3i>& triangles,
                          Eigen::Matrix3Xd* normals);

// The triangles around each vertex: those of vertex v are triangles[start[v] .. start[v + 1]).
struct VertexTriangles {
  std::vector<int> start;
  std::vector<int> triangles;
};
VertexTriangles BuildVertexTriangles(int vertex_count, const std::vector<Eigen::Vector3i>& triangles);
// ComputeVertexNormals at the listed vertices only (the few a drawing needs): their columns of
// `normals` are set, the others kept (the matrix is zeroed first when it is not 3 × V).
void ComputeVertexNormalsAt(const Eigen::Matrix3Xd& positions, const std::vector<Eigen::Vector3i>& triangles,
                            const VertexTriangles& around, const std::vector<int>& vertices, Eigen::Matrix3Xd* normals);

}  // namespace facecap
