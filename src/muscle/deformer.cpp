#include "muscle/deformer.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace facecap {
namespace {

constexpr double kHalfPi = std::numbers::pi / 2.0;
constexpr int kJawSamples = 32;  // candidate search over the jaw range

Eigen::Vector3d Rotate(const Eigen::Vector3d& axis, double angle, const Eigen::Vector3d& v) {
  const double c = std::cos(angle);
  const double s = std::sin(angle);
  return v * c + axis.cross(v) * s + axis * (axis.dot(v) * (1.0 - c));
}

}  // namespace

FaceDeformer::FaceDeformer(const FaceModel* face) : face_(face) { Rebuild(); }

FaceDeformer::Prepared FaceDeformer::Prepare(const Muscle& m) {
  Prepared pm{};
  pm.type = m.type;
  pm.profile = m.profile;
  if (m.type == MuscleType::kLinear) {
    pm.anchor = m.origin;
    pm.axis = (m.insertion - m.origin).normalized();
    pm.cos_zone = std::cos(m.zone_rad);
    pm.inv_one_minus_cos = 1.0 / (1.0 - pm.cos_zone);
    pm.inv_cos = 1.0 / pm.cos_zone;
    pm.rs = m.rs;
    pm.rf = m.rf;
    pm.rs_scale = kHalfPi / m.rs;
    pm.fall_scale = kHalfPi / (m.rf - m.rs);
  } else {
    pm.anchor = m.centre;
    pm.axes_scaled = m.semi_axes.cwiseInverse().asDiagonal() * m.axes;
    pm.s = m.falloff_start;
    pm.s_scale = kHalfPi / m.falloff_start;
    pm.s_fall_scale = kHalfPi / (1.0 - m.falloff_start);
  }
  return pm;
}

// Mirrors UnitDisplacement (muscle.cpp) with the constants hoisted; tests hold the two equal.
Eigen::Vector3d FaceDeformer::Displace(const Prepared& pm, const Eigen::Vector3d& p) {
  if (pm.type == MuscleType::kLinear) {
    const Eigen::Vector3d q = p - pm.anchor;
    const double d2 = q.squaredNorm();
    if (!(d2 > 0.0) || d2 > pm.rf * pm.rf) return Eigen::Vector3d::Zero();
    const double d = std::sqrt(d2);
    const double cos_alpha = pm.axis.dot(q) / d;
    if (cos_alpha < pm.cos_zone) return Eigen::Vector3d::Zero();
    if (pm.profile == MuscleProfile::kPaper) {
      const double a = (cos_alpha - pm.cos_zone) * pm.inv_one_minus_cos;
      const double r = d < pm.rs ? std::cos(pm.rs_scale * (pm.rs - d))
                                 : std::cos(pm.fall_scale * (d - pm.rs));
      return q * (-a * r / d);
    }
    const double a = 1.0 - cos_alpha * pm.inv_cos;
    const double r = d < pm.rs ? 1.0 : std::cos(pm.fall_scale * (d - pm.rs));
    return q * (a * r);
  }
  const Eigen::Vector3d e = pm.anchor - p;
  const double rho = (pm.axes_scaled * e).norm();
  if (!(rho > 0.0) || rho > 1.0) return Eigen::Vector3d::Zero();
  const double r = rho < pm.s ? std::cos(pm.s_scale * (pm.s - rho))
                              : std::cos(pm.s_fall_scale * (rho - pm.s));
  return e * (r / e.norm());
}

void FaceDeformer::Rebuild() {
  const FaceModel& face = *face_;
  const int n = face.VertexCount();
  const auto& muscles = face.rig.muscles;
  prepared_.clear();
  for (const Muscle& m : muscles) prepared_.push_back(Prepare(m));

  jaw_vertices_.clear();
  for (int v = 0; v < n; ++v) {
    if (face.jaw_weights[v] > 0.0) jaw_vertices_.push_back(v);
  }

  candidates_.assign(muscles.size(), {});
  const Jaw& jaw = face.rig.jaw;
  const double step = (jaw.max_rad - jaw.min_rad) / kJawSamples;
  for (size_t mi = 0; mi < muscles.size(); ++mi) {
    const Muscle& m = muscles[mi];
    const Eigen::Vector3d anchor = m.AnchorPoint();
    const double radius = m.InfluenceRadius();
    for (int v = 0; v < n; ++v) {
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
      if (reach) candidates_[mi].push_back(v);
    }
  }

  std::vector<std::vector<int>> per_vertex(n);
  for (size_t mi = 0; mi < muscles.size(); ++mi) {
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
    const Prepared& pm = prepared_[mi];
    for (int v : candidates_[mi]) {
      positions->col(v) += k * Displace(pm, jaw_rotated_.col(v));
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
    if (k != 0.0) p += k * Displace(prepared_[mi], pt);
  }
  return p;
}

Eigen::Matrix3Xd FaceDeformer::VertexJacobian(const Eigen::VectorXd& dofs_in, int v) const {
  const FaceModel& face = *face_;
  const Eigen::VectorXd dofs = face.ClampDofs(dofs_in);
  Eigen::Matrix3Xd jac = Eigen::Matrix3Xd::Zero(3, face.DofCount());
  const double theta = dofs[face.JawDof()];
  const Eigen::Vector3d pt = JawRotated(v, theta);
  Eigen::Matrix3d chain = Eigen::Matrix3d::Identity();
  for (int i = vertex_muscle_start_[v]; i < vertex_muscle_start_[v + 1]; ++i) {
    const int mi = vertex_muscles_[i];
    Eigen::Matrix3d d_disp;
    jac.col(mi) = UnitDisplacement(face.rig.muscles[mi], pt, &d_disp);
    chain += dofs[mi] * d_disp;
  }
  const double w = face.jaw_weights[v];
  if (w > 0.0) {
    const Jaw& jaw = face.rig.jaw;
    jac.col(face.JawDof()) = chain * (w * jaw.axis.cross(pt - jaw.pivot));
  }
  return jac;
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
  const Eigen::Matrix3d r =
      (Eigen::AngleAxisd(dofs[face.GazeYawDof()], Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(-dofs[face.GazePitchDof()], Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  t.linear() = r;
  t.translation() = c - r * c;
  return t;
}

void DeformNaive(const FaceModel& face, const Eigen::VectorXd& dofs_in,
                 Eigen::Matrix3Xd* positions) {
  const Eigen::VectorXd dofs = face.ClampDofs(dofs_in);
  const double theta = dofs[face.JawDof()];
  const Jaw& jaw = face.rig.jaw;
  const int n = face.VertexCount();
  positions->resize(3, n);
  for (int v = 0; v < n; ++v) {
    const Eigen::Vector3d p0 = face.neutral.col(v);
    const Eigen::Vector3d pt =
        jaw.pivot + Rotate(jaw.axis, face.jaw_weights[v] * theta, p0 - jaw.pivot);
    Eigen::Vector3d p = pt;
    for (size_t mi = 0; mi < face.rig.muscles.size(); ++mi) {
      p += dofs[static_cast<Eigen::Index>(mi)] * UnitDisplacement(face.rig.muscles[mi], pt);
    }
    positions->col(v) = p;
  }
}

void ComputeVertexNormals(const Eigen::Matrix3Xd& positions,
                          const std::vector<Eigen::Vector3i>& triangles,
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

}  // namespace facecap
