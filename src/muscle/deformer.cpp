#include "muscle/deformer.h"

#include <algorithm>
#include <cmath>

namespace facecap {
namespace {

constexpr int kJawSamples = 32;  // candidate search over the jaw range

Eigen::Vector3d Rotate(const Eigen::Vector3d& axis, double angle, const Eigen::Vector3d& v) {
  const double c = std::cos(angle);
  const double s = std::sin(angle);
  return v * c + axis.cross(v) * s + axis * (axis.dot(v) * (1.0 - c));
}

}  // namespace

FaceDeformer::FaceDeformer(const FaceModel* face) : face_(face) { Rebuild(); }

void FaceDeformer::Rebuild() {
  const FaceModel& face = *face_;
  const int n = face.VertexCount();
  const auto& muscles = face.rig.muscles;
  prepared_.clear();
  for (const Muscle& m : muscles) prepared_.emplace_back(m);

  jaw_vertices_.clear();
  for (int v = 0; v < n; ++v) {
    if (face.jaw_weights[v] > 0.0) jaw_vertices_.push_back(v);
  }

  candidates_.assign(muscles.size(), {});
  for (size_t mi = 0; mi < muscles.size(); ++mi) candidates_[mi] = ReachableVertices(static_cast<int>(mi));
  IndexVertexMuscles();
}

void FaceDeformer::RebuildMuscles(const std::vector<int>& muscles) {
  if (prepared_.size() != face_->rig.muscles.size()) {
    Rebuild();
    return;
  }
  for (int mi : muscles) {
    if (mi < 0 || mi >= static_cast<int>(prepared_.size())) continue;
    prepared_[mi] = PreparedMuscle(face_->rig.muscles[mi]);
    candidates_[mi] = ReachableVertices(mi);
  }
  IndexVertexMuscles();
}

std::vector<int> FaceDeformer::ReachableVertices(int mi) const {
  const FaceModel& face = *face_;
  const Muscle& m = face.rig.muscles[mi];
  const Jaw& jaw = face.rig.jaw;
  const double step = (jaw.max_rad - jaw.min_rad) / kJawSamples;
  const Eigen::Vector3d anchor = m.AnchorPoint();
  const double radius = m.InfluenceRadius();
  std::vector<int> out;
  for (int v = 0; v < face.VertexCount(); ++v) {
    const double w = face.jaw_weights[v];
    const Eigen::Vector3d p0 = face.neutral.col(v);
    bool reach = false;
    if (w <= 0.0) {
      reach = InZone(m, p0);
    } else {
      // Distance-only test along the jaw arc, widened by half the chord between samples.
      const double slack = 0.5 * w * step * (p0 - jaw.pivot).norm() + 1e-9;
      for (int s = 0; s <= kJawSamples && !reach; ++s) {
        const Eigen::Vector3d p = JawRotated(v, jaw.min_rad + s * step);
        reach = (p - anchor).norm() <= radius + slack;
      }
    }
    if (reach) out.push_back(v);
  }
  return out;
}

void FaceDeformer::IndexVertexMuscles() {
  const int n = face_->VertexCount();
  std::vector<std::vector<int>> per_vertex(n);
  for (size_t mi = 0; mi < candidates_.size(); ++mi) {
    for (int v : candidates_[mi]) per_vertex[v].push_back(static_cast<int>(mi));
  }
  vertex_muscle_start_.assign(n + 1, 0);
  vertex_muscles_.clear();
  for (int v = 0; v < n; ++v) {
    vertex_muscle_start_[v] = static_cast<int>(vertex_muscles_.size());
    vertex_muscles_.insert(vertex_muscles_.end(), per_vertex[v].begin(), per_vertex[v].end());
  }
  vertex_muscle_start_[n] = static_cast<int>(vertex_muscles_.size());
}

Eigen::Vector3d FaceDeformer::JawRotated(int v, double theta) const {
  const FaceModel& face = *face_;
  const double w = face.jaw_weights[v];
  const Eigen::Vector3d p0 = face.neutral.col(v);
  if (w <= 0.0 || theta == 0.0) return p0;
  const Jaw& jaw = face.rig.jaw;
  return jaw.pivot + Rotate(jaw.axis, w * theta, p0 - jaw.pivot);
}

void FaceDeformer::Deform(const Eigen::VectorXd& dofs_in, Eigen::Matrix3Xd* positions) const {
  const FaceModel& face = *face_;
  const Eigen::VectorXd dofs = face.ClampDofs(dofs_in);
  const double theta = dofs[face.JawDof()];
  jaw_rotated_ = face.neutral;
  if (theta != 0.0) {
    for (int v : jaw_vertices_) jaw_rotated_.col(v) = JawRotated(v, theta);
  }
  *positions = jaw_rotated_;
  for (size_t mi = 0; mi < prepared_.size(); ++mi) {
    const double k = dofs[static_cast<Eigen::Index>(mi)];
    if (k == 0.0) continue;
    const PreparedMuscle& pm = prepared_[mi];
    for (int v : candidates_[mi]) {
      positions->col(v) += k * pm.Displacement(jaw_rotated_.col(v));
    }
  }
}

Eigen::Vector3d FaceDeformer::DeformVertex(const Eigen::VectorXd& dofs_in, int v) const {
  const FaceModel& face = *face_;
  const Eigen::VectorXd dofs = face.ClampDofs(dofs_in);
  const Eigen::Vector3d pt = JawRotated(v, dofs[face.JawDof()]);
  Eigen::Vector3d p = pt;
  for (int i = vertex_muscle_start_[v]; i < vertex_muscle_start_[v + 1]; ++i) {
    const int mi = vertex_muscles_[i];
    const double k = dofs[mi];
    if (k != 0.0) p += k * prepared_[mi].Displacement(pt);
  }
  return p;
}

Eigen::Matrix3Xd FaceDeformer::VertexJacobian(const Eigen::VectorXd& dofs_in, int v) const {
  const Eigen::VectorXd dofs = face_->ClampDofs(dofs_in);
  Eigen::Matrix3Xd positions(3, 1);
  Eigen::MatrixXd jac(3, face_->DofCount());
  EvaluateVertices(dofs, {v}, &positions, &jac);
  return jac;
}

void FaceDeformer::EvaluateVertices(const Eigen::VectorXd& dofs, const std::vector<int>& vertices,
                                    Eigen::Matrix3Xd* positions, Eigen::MatrixXd* jacobian) const {
  const FaceModel& face = *face_;
  const Eigen::Index n = static_cast<Eigen::Index>(vertices.size());
  positions->resize(3, n);
  if (jacobian) {
    jacobian->resize(3 * n, face.DofCount());
    jacobian->setZero();
  }
  const double theta = dofs[face.JawDof()];
  const Jaw& jaw = face.rig.jaw;
  for (Eigen::Index i = 0; i < n; ++i) {
    const int v = vertices[static_cast<size_t>(i)];
    const Eigen::Vector3d pt = JawRotated(v, theta);
    Eigen::Vector3d p = pt;
    Eigen::Matrix3d chain = Eigen::Matrix3d::Identity();
    for (int c = vertex_muscle_start_[v]; c < vertex_muscle_start_[v + 1]; ++c) {
      const int mi = vertex_muscles_[c];
      const double k = dofs[mi];
      if (jacobian) {
        Eigen::Matrix3d d_disp;
        const Eigen::Vector3d unit = prepared_[mi].Displacement(pt, &d_disp);
        jacobian->block<3, 1>(3 * i, mi) = unit;
        p += k * unit;
        chain += k * d_disp;
      } else if (k != 0.0) {
        p += k * prepared_[mi].Displacement(pt);
      }
    }
    positions->col(i) = p;
    const double w = face.jaw_weights[v];
    if (jacobian && w > 0.0) {
      jacobian->block<3, 1>(3 * i, face.JawDof()) = chain * (w * jaw.axis.cross(pt - jaw.pivot));
    }
  }
}

std::vector<int> FaceDeformer::VertexDofs(int v) const {
  std::vector<int> out(vertex_muscles_.begin() + vertex_muscle_start_[v],
                       vertex_muscles_.begin() + vertex_muscle_start_[v + 1]);
  if (face_->jaw_weights[v] > 0.0) out.push_back(face_->JawDof());
  return out;
}

Eigen::Isometry3d FaceDeformer::EyeFromNeutral(const Eigen::VectorXd& dofs_in, int eye) const {
  const FaceModel& face = *face_;
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  if (!face.HasGaze()) return t;
  const Eigen::VectorXd dofs = face.ClampDofs(dofs_in);
  const Eigen::Vector3d c = face.rig.eyes[eye].centre;
  const Eigen::Matrix3d r = GazeRotation(face, dofs);
  t.linear() = r;
  t.translation() = c - r * c;
  return t;
}

Eigen::Matrix3d GazeRotation(const FaceModel& face, const Eigen::VectorXd& dofs_in) {
  if (!face.HasGaze()) return Eigen::Matrix3d::Identity();
  const Eigen::VectorXd dofs = face.ClampDofs(dofs_in);
  return (Eigen::AngleAxisd(dofs[face.GazeYawDof()], Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(-dofs[face.GazePitchDof()], Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

void DeformNaive(const FaceModel& face, const Eigen::VectorXd& dofs_in, Eigen::Matrix3Xd* positions) {
  const Eigen::VectorXd dofs = face.ClampDofs(dofs_in);
  const double theta = dofs[face.JawDof()];
  const Jaw& jaw = face.rig.jaw;
  const int n = face.VertexCount();
  positions->resize(3, n);
  for (int v = 0; v < n; ++v) {
    const Eigen::Vector3d p0 = face.neutral.col(v);
    const Eigen::Vector3d pt = jaw.pivot + Rotate(jaw.axis, face.jaw_weights[v] * theta, p0 - jaw.pivot);
    Eigen::Vector3d p = pt;
    for (size_t mi = 0; mi < face.rig.muscles.size(); ++mi) {
      p += dofs[static_cast<Eigen::Index>(mi)] * UnitDisplacement(face.rig.muscles[mi], pt);
    }
    positions->col(v) = p;
  }
}

void ComputeVertexNormals(const Eigen::Matrix3Xd& positions, const std::vector<Eigen::Vector3i>& triangles,
                          Eigen::Matrix3Xd* normals) {
  normals->setZero(3, positions.cols());
  for (const Eigen::Vector3i& t : triangles) {
    const Eigen::Vector3d a = positions.col(t[0]);
    const Eigen::Vector3d n = (positions.col(t[1]) - a).cross(positions.col(t[2]) - a);
    normals->col(t[0]) += n;
    normals->col(t[1]) += n;
    normals->col(t[2]) += n;
  }
  for (Eigen::Index v = 0; v < normals->cols(); ++v) {
    const double len = normals->col(v).norm();
    if (len > 0.0) normals->col(v) /= len;
  }
}

VertexTriangles BuildVertexTriangles(int vertex_count, const std::vector<Eigen::Vector3i>& triangles) {
  VertexTriangles out;
  out.start.assign(static_cast<size_t>(vertex_count) + 1, 0);
  for (const Eigen::Vector3i& t : triangles) {
    for (int k = 0; k < 3; ++k) ++out.start[t[k] + 1];
  }
  for (int v = 0; v < vertex_count; ++v) out.start[v + 1] += out.start[v];
  out.triangles.resize(out.start.back());
  std::vector<int> next(out.start.begin(), out.start.end() - 1);
  for (int i = 0; i < static_cast<int>(triangles.size()); ++i) {
    for (int k = 0; k < 3; ++k) out.triangles[next[triangles[i][k]]++] = i;
  }
  return out;
}

void ComputeVertexNormalsAt(const Eigen::Matrix3Xd& positions, const std::vector<Eigen::Vector3i>& triangles,
                            const VertexTriangles& around, const std::vector<int>& vertices,
                            Eigen::Matrix3Xd* normals) {
  if (normals->cols() != positions.cols()) normals->setZero(3, positions.cols());
  for (const int v : vertices) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int i = around.start[v]; i < around.start[v + 1]; ++i) {
      const Eigen::Vector3i& t = triangles[around.triangles[i]];
      const Eigen::Vector3d a = positions.col(t[0]);
      sum += (positions.col(t[1]) - a).cross(positions.col(t[2]) - a);
    }
    const double len = sum.norm();
    normals->col(v) = len > 0.0 ? Eigen::Vector3d(sum / len) : Eigen::Vector3d::Zero();
  }
}

}  // namespace facecap
