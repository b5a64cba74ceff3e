// The forward model of method.md §4: neutral positions → jaw hinge → sum of muscle displacements
// evaluated at the jaw-rotated positions → eyelids → deformed positions and normals; plus the
// exact per-DOF Jacobian columns the inverse kinematics needs.
//
//   p_mj = p_θ + Σ_m k_m · δ_m(p_θ),   p_θ = r + Rot(a, w·θ)(p₀ − r)
//   ∂p_mj/∂k_m = δ_m(p_θ)                                   (exact: linear in k)
//   ∂p_mj/∂θ   = (I + Σ_m k_m ∂δ_m/∂p |p_θ) · w · a × (p_θ − r)   (exact; method.md gives its
//                                                                first term, the paper's Eq. 15)
// Eyelids last (method.md §3 "Eyelids"), per eye with a lid, blink b ∈ [0, 1] and gaze pitch ψ:
// each lid (upper, lower) a hinge on the corner-to-corner direction a_l through the eye centre c,
// the vertex's lid weight w_l (from its neutral position) and the lid's hinge angle
//   β(b, ψ) = b · β_shut + ψ · (f_open + (f_shut − f_open) · b)
// (upper lid: β_shut = Δφ, which carries the upper margin onto the lower, and the lids' shares of
// the eye's vertical turn; lower lid: β_shut = 0, f_open = f_shut):
//   p = c + Rot(a_l, w_l · β)(p_mj − c)               (skipped when β = 0: bit-identical)
//   ∂p/∂b = w_l ∂β/∂b · a_l × (p − c),   ∂p/∂ψ = w_l ∂β/∂ψ · a_l × (p − c),
//   every other column ∂p/∂x = Rot · ∂p_mj/∂x
// The gaze yaw moves only the eyeballs (EyeFromNeutral).
//
// Each muscle precomputes the vertices it can ever reach (over the whole jaw range), and each lid
// the vertices with w_l > 0, so a frame costs the size of the zones, not vertices × muscles.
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

  // Exact ∂p_v/∂dofs (3 × DofCount) at `dofs` (clamped). The gaze yaw's column is zero for the
  // skin; a blink's and the gaze pitch's are zero off the lids.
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
  // DOFs that can move vertex v: muscles whose candidate set holds it, the jaw if w > 0, then the
  // blink and the gaze pitch where a lid whose weight at v is > 0 turns with them (each once).
  std::vector<int> VertexDofs(int v) const;

  // The vertices an eye's upper lid (which blinks) or lower lid moves (w_l > 0, ascending) and
  // their weights; empty for an eye without a lid.
  enum class LidPart { kUpper, kLower };
  const std::vector<int>& LidVertices(int eye, LidPart part = LidPart::kUpper) const;
  const std::vector<double>& LidWeights(int eye, LidPart part = LidPart::kUpper) const;

  // Rigid motion of eye `eye` for the gaze in `dofs`: yaw > 0 looks toward +x, pitch > 0 up.
  Eigen::Isometry3d EyeFromNeutral(const Eigen::VectorXd& dofs, int eye) const;

 private:
  // One lid's hinge (method.md §3 "Eyelids"), from the neutral positions.
  struct PreparedLid {
    int blink_dof = -1;                                // the eye's blink DOF
    int pitch_dof = -1;                                // the gaze pitch it follows (−1: no gaze)
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // the eye centre c
    Eigen::Vector3d axis = Eigen::Vector3d::UnitX();   // a_l, the corners' direction
    double shut = 0.0;                                 // β_shut (rad): Δφ for the upper lid, 0 for the lower
    double follow_open = 0.0;                          // f_open: hinge angle per radian of gaze pitch, eye open
    double follow_shut = 0.0;                          // f_shut: the same, eye shut
    std::vector<int> vertices;                         // w_l > 0, ascending
    std::vector<double> weights;                       // w_l, alongside
    double Angle(double blink, double pitch) const {
      return blink * shut + pitch * (follow_open + (follow_shut - follow_open) * blink);
    }
    double AngleByBlink(double pitch) const { return shut + pitch * (follow_shut - follow_open); }
    double AngleByPitch(double blink) const { return follow_open + (follow_shut - follow_open) * blink; }
    double Blink(const Eigen::VectorXd& dofs) const { return blink_dof >= 0 ? dofs[blink_dof] : 0.0; }
    double Pitch(const Eigen::VectorXd& dofs) const { return pitch_dof >= 0 ? dofs[pitch_dof] : 0.0; }
  };

  std::vector<int> ReachableVertices(int muscle) const;  // sorted
  void IndexVertexMuscles();                             // the per-vertex muscle lists from candidates_
  void PrepareLids();                                    // lids_ and the per-vertex lid lists

  const FaceModel* face_;
  std::vector<PreparedMuscle> prepared_;
  std::vector<std::vector<int>> candidates_;
  std::vector<int> jaw_vertices_;         // vertices with jaw weight > 0
  std::vector<int> vertex_muscle_start_;  // CSR: muscles that can reach each vertex
  std::vector<int> vertex_muscles_;
  std::vector<PreparedLid> lids_;      // 2e: eye e's upper lid, 2e + 1 its lower (empty: no lid)
  std::vector<int> vertex_lid_start_;  // CSR: the lids that move each vertex, in lids_ order
  std::vector<int> vertex_lids_;       // index into lids_
  std::vector<double> vertex_lid_weights_;
  mutable Eigen::Matrix3Xd jaw_rotated_;  // workspace
};

// Reference implementation for tests and the benchmark baseline: every vertex against every
// muscle through UnitDisplacement and every lid through its weight, no precomputation.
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
