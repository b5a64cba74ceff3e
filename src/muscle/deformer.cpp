#include "muscle/deformer.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "util/smoothstep.h"

namespace facecap {
namespace {

constexpr int kJawSamples = 32;  // candidate search over the jaw range
constexpr double kDeg = std::numbers::pi / 180.0;

// The lid weight's edges (method.md §3 "Eyelids"): along the corners (fractions of the corner
// line), about the hinge from the lid's margin (radians, positive away from the fissure: toward
// the brow for the upper lid, the cheek for the lower) and out from the eye centre (mm beyond the
// eyeball's radius).
constexpr double kLidSideRamp = 0.3;
constexpr double kLidFissureZero = -6.0 * kDeg, kLidFissureFull = -2.0 * kDeg;
constexpr double kUpperLidOuterFull = 20.0 * kDeg, kUpperLidOuterZero = 50.0 * kDeg;
constexpr double kLowerLidOuterFull = 12.0 * kDeg, kLowerLidOuterZero = 35.0 * kDeg;
constexpr double kLidDepthFullMm = 4.0, kLidDepthZeroMm = 10.0, kLidBeyondMarginMm = 2.0, kLidMarginFadeMm = 3.0;

// Where a lid's weight starts and ends fading with the distance from the eye centre (method.md §3
// "Eyelids"): from 4 mm beyond the eyeball to 10 mm beyond it, or, where the margins stand further
// out (GeoFace's rim stands 5-8 mm in front of its eyeball), from 2 mm beyond the farther margin
// over 3 mm (the brow above is not the lid's).
struct LidDepth {
  double full, zero;
};
LidDepth LidDepthOf(const FaceModel& face, const EyeSpec& eye) {
  const double margin = std::max((face.neutral.col(eye.lid.upper) - eye.centre).norm(),
                                 (face.neutral.col(eye.lid.lower) - eye.centre).norm());
  const double full =
      std::max(eye.radius + kLidDepthFullMm / face.mm_per_unit, margin + kLidBeyondMarginMm / face.mm_per_unit);
  return {full, std::max(eye.radius + kLidDepthZeroMm / face.mm_per_unit, full + kLidMarginFadeMm / face.mm_per_unit)};
}

Eigen::Vector3d Rotate(const Eigen::Vector3d& axis, double angle, const Eigen::Vector3d& v) {
  const double c = std::cos(angle);
  const double s = std::sin(angle);
  return v * c + axis.cross(v) * s + axis * (axis.dot(v) * (1.0 - c));
}

// The matrix of Rotate(axis, angle, ·).
Eigen::Matrix3d RotationMatrix(const Eigen::Vector3d& axis, double angle) {
  const double c = std::cos(angle);
  const double s = std::sin(angle);
  Eigen::Matrix3d cross;
  cross << 0.0, -axis.z(), axis.y(), axis.z(), 0.0, -axis.x(), -axis.y(), axis.x(), 0.0;
  return c * Eigen::Matrix3d::Identity() + s * cross + (1.0 - c) * axis * axis.transpose();
}

// The angle about unit `axis` from u to v (both taken orthogonal to the axis), in (−π, π].
double SignedAngle(const Eigen::Vector3d& u, const Eigen::Vector3d& v, const Eigen::Vector3d& axis) {
  return std::atan2(axis.dot(u.cross(v)), u.dot(v));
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
  PrepareLids();
}

void FaceDeformer::PrepareLids() {
  const FaceModel& face = *face_;
  const int n = face.VertexCount();
  const int eyes = static_cast<int>(face.rig.eyes.size());
  lids_.assign(2 * static_cast<size_t>(eyes), PreparedLid{});
  for (int e = 0; e < eyes; ++e) {
    const EyeSpec& eye = face.rig.eyes[e];
    if (!eye.lid.valid()) continue;
    const Eigen::Vector3d& c = eye.centre;
    const Eigen::Vector3d inner = face.neutral.col(eye.lid.inner), outer = face.neutral.col(eye.lid.outer);
    const Eigen::Vector3d corners = outer - inner;
    if (!(corners.norm() > 0.0)) continue;  // degenerate (FaceModel::Validate refuses it): no motion
    const Eigen::Vector3d a = corners.normalized();
    auto across = [&](const Eigen::Vector3d& d) { return Eigen::Vector3d(d - a * a.dot(d)); };
    const Eigen::Vector3d u = across(face.neutral.col(eye.lid.upper) - c);
    const Eigen::Vector3d l = across(face.neutral.col(eye.lid.lower) - c);
    if (!(u.norm() > 0.0 && l.norm() > 0.0)) continue;
    const double delta_phi = SignedAngle(u, l, a);
    if (delta_phi == 0.0 || !std::isfinite(delta_phi)) continue;
    // The eye turns by −ψ about +x (GazeRotation); a lid following it by a share f turns about its
    // own hinge by −f ψ (a·x), the part of that turn about a.
    const double per_pitch = -a.x();
    PreparedLid& upper = lids_[2 * static_cast<size_t>(e)];
    PreparedLid& lower = lids_[2 * static_cast<size_t>(e) + 1];
    for (PreparedLid* lid : {&upper, &lower}) {
      lid->blink_dof = face.LidDof(e);
      lid->pitch_dof = face.HasGaze() ? face.GazePitchDof() : -1;
      lid->centre = c;
      lid->axis = a;
    }
    upper.shut = delta_phi + std::copysign(eye.lid.shut_past_deg * kDeg, delta_phi);
    upper.follow_open = eye.lid.upper_follow * per_pitch;
    upper.follow_shut = lower.follow_open = lower.follow_shut = eye.lid.lower_follow * per_pitch;
    // φ from a margin, positive away from the other margin: toward the brow from the upper one,
    // toward the cheek from the lower.
    const double away_from_lower = delta_phi > 0.0 ? -1.0 : 1.0;
    const double t_inner = a.dot(inner - c), t_outer = a.dot(outer - c);
    const LidDepth depth_range = LidDepthOf(face, eye);
    const double r_full = depth_range.full, r_zero = depth_range.zero;
    for (int v = 0; v < n; ++v) {
      const Eigen::Vector3d d = face.neutral.col(v) - c;
      if (d.z() < 0.0) continue;  // behind the eye centre's plane (forward is +z)
      const double t = (a.dot(d) - t_inner) / (t_outer - t_inner);
      const double side = Smoothstep(t, 0.0, kLidSideRamp) * Smoothstep(1.0 - t, 0.0, kLidSideRamp);
      if (side <= 0.0) continue;
      const double depth = 1.0 - Smoothstep(d.norm(), r_full, r_zero);
      const double phi_upper = away_from_lower * SignedAngle(u, across(d), a);
      const double phi_lower = -away_from_lower * SignedAngle(l, across(d), a);
      const double w_upper = side * depth * Smoothstep(phi_upper, kLidFissureZero, kLidFissureFull) *
                             (1.0 - Smoothstep(phi_upper, kUpperLidOuterFull, kUpperLidOuterZero));
      const double w_lower = side * depth * Smoothstep(phi_lower, kLidFissureZero, kLidFissureFull) *
                             (1.0 - Smoothstep(phi_lower, kLowerLidOuterFull, kLowerLidOuterZero));
      if (w_upper > 0.0) {
        upper.vertices.push_back(v);
        upper.weights.push_back(w_upper);
      }
      if (w_lower > 0.0) {
        lower.vertices.push_back(v);
        lower.weights.push_back(w_lower);
      }
    }
  }
  // Per vertex, the lids that move it, in eye order (the order they are applied in).
  vertex_lid_start_.assign(static_cast<size_t>(n) + 1, 0);
  for (const PreparedLid& lid : lids_) {
    for (int v : lid.vertices) ++vertex_lid_start_[v + 1];
  }
  for (int v = 0; v < n; ++v) vertex_lid_start_[v + 1] += vertex_lid_start_[v];
  vertex_lids_.assign(static_cast<size_t>(vertex_lid_start_[n]), 0);
  vertex_lid_weights_.assign(static_cast<size_t>(vertex_lid_start_[n]), 0.0);
  std::vector<int> next(vertex_lid_start_.begin(), vertex_lid_start_.end() - 1);
  for (int k = 0; k < static_cast<int>(lids_.size()); ++k) {
    const PreparedLid& lid = lids_[k];
    for (size_t i = 0; i < lid.vertices.size(); ++i) {
      const int slot = next[lid.vertices[i]]++;
      vertex_lids_[slot] = k;
      vertex_lid_weights_[slot] = lid.weights[i];
    }
  }
}

const std::vector<int>& FaceDeformer::LidVertices(int eye, LidPart part) const {
  static const std::vector<int> kNone;
  const size_t k = 2 * static_cast<size_t>(eye) + (part == LidPart::kLower ? 1 : 0);
  return eye >= 0 && k < lids_.size() ? lids_[k].vertices : kNone;
}

const std::vector<double>& FaceDeformer::LidWeights(int eye, LidPart part) const {
  static const std::vector<double> kNone;
  const size_t k = 2 * static_cast<size_t>(eye) + (part == LidPart::kLower ? 1 : 0);
  return eye >= 0 && k < lids_.size() ? lids_[k].weights : kNone;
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
  Eigen::Vector3d p0 = face.neutral.col(v);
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
  // The lids last, about their hinges; a lid at angle 0 (open, gaze level) is skipped, which
  // leaves the face bit-identical.
  for (const PreparedLid& lid : lids_) {
    if (lid.vertices.empty()) continue;
    const double angle = lid.Angle(lid.Blink(dofs), lid.Pitch(dofs));
    if (angle == 0.0) continue;
    for (size_t i = 0; i < lid.vertices.size(); ++i) {
      const int v = lid.vertices[i];
      const Eigen::Vector3d d = positions->col(v) - lid.centre;
      positions->col(v) = lid.centre + Rotate(lid.axis, angle * lid.weights[i], d);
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
  for (int i = vertex_lid_start_[v]; i < vertex_lid_start_[v + 1]; ++i) {
    const PreparedLid& lid = lids_[vertex_lids_[i]];
    const double angle = lid.Angle(lid.Blink(dofs), lid.Pitch(dofs));
    if (angle == 0.0) continue;
    const Eigen::Vector3d d = p - lid.centre;
    p = lid.centre + Rotate(lid.axis, angle * vertex_lid_weights_[i], d);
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
    const double w = face.jaw_weights[v];
    if (jacobian && w > 0.0) {
      jacobian->block<3, 1>(3 * i, face.JawDof()) = chain * (w * jaw.axis.cross(pt - jaw.pivot));
    }
    // The lids, in lids_ order: each rotates the position and every column before it (a lid DOF
    // that earlier lids share, once), then adds its own columns w_l ∂β · a_l × (p − c).
    const int first_lid = vertex_lid_start_[v];
    for (int c = first_lid; c < vertex_lid_start_[v + 1]; ++c) {
      const PreparedLid& lid = lids_[vertex_lids_[c]];
      const double lid_weight = vertex_lid_weights_[c];
      const double blink = lid.Blink(dofs), pitch = lid.Pitch(dofs);
      const double angle = lid.Angle(blink, pitch) * lid_weight;
      if (angle != 0.0) {
        const Eigen::Vector3d d = p - lid.centre;
        p = lid.centre + Rotate(lid.axis, angle, d);
        if (jacobian) {
          const Eigen::Matrix3d rot = RotationMatrix(lid.axis, angle);
          auto carry = [&](int dof) {
            const Eigen::Vector3d before = jacobian->block<3, 1>(3 * i, dof);
            jacobian->block<3, 1>(3 * i, dof) = rot * before;
          };
          for (int m = vertex_muscle_start_[v]; m < vertex_muscle_start_[v + 1]; ++m) carry(vertex_muscles_[m]);
          if (w > 0.0) carry(face.JawDof());
          // Each distinct DOF of the earlier lids (a handful at most: the check is quadratic).
          auto met_before = [&](int dof, int upto, bool include_blink_of_upto) {
            for (int k = first_lid; k < upto; ++k) {
              const PreparedLid& e = lids_[vertex_lids_[k]];
              if (e.blink_dof == dof || e.pitch_dof == dof) return true;
            }
            return include_blink_of_upto && lids_[vertex_lids_[upto]].blink_dof == dof;
          };
          for (int earlier = first_lid; earlier < c; ++earlier) {
            const PreparedLid& e = lids_[vertex_lids_[earlier]];
            if (e.blink_dof >= 0 && !met_before(e.blink_dof, earlier, false)) carry(e.blink_dof);
            if (e.pitch_dof >= 0 && !met_before(e.pitch_dof, earlier, true)) carry(e.pitch_dof);
          }
        }
      }
      if (jacobian) {
        const Eigen::Vector3d turn = lid_weight * lid.axis.cross(p - lid.centre);
        if (lid.blink_dof >= 0) jacobian->block<3, 1>(3 * i, lid.blink_dof) += lid.AngleByBlink(pitch) * turn;
        if (lid.pitch_dof >= 0) jacobian->block<3, 1>(3 * i, lid.pitch_dof) += lid.AngleByPitch(blink) * turn;
      }
    }
    positions->col(i) = p;
  }
}

std::vector<int> FaceDeformer::VertexDofs(int v) const {
  std::vector<int> out(vertex_muscles_.begin() + vertex_muscle_start_[v],
                       vertex_muscles_.begin() + vertex_muscle_start_[v + 1]);
  if (face_->jaw_weights[v] > 0.0) out.push_back(face_->JawDof());
  auto add = [&](int dof) {
    if (dof >= 0 && std::find(out.begin(), out.end(), dof) == out.end()) out.push_back(dof);
  };
  for (int i = vertex_lid_start_[v]; i < vertex_lid_start_[v + 1]; ++i) {
    const PreparedLid& lid = lids_[vertex_lids_[i]];
    if (lid.shut != 0.0 || lid.follow_shut != lid.follow_open) add(lid.blink_dof);
    if (lid.follow_open != 0.0 || lid.follow_shut != 0.0) add(lid.pitch_dof);
  }
  std::sort(out.begin(), out.end());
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
  // Each lid's hinge, worked out here from the neutral positions (its weights per vertex below,
  // for every vertex): the upper lid closes onto the lower and follows the gaze pitch by its share,
  // the lower lid follows by its own.
  struct Hinge {
    Eigen::Vector3d c, a, margin;
    double away, angle, t_inner, t_outer;
    LidDepth depth;
    double outer_full, outer_zero;
  };
  std::vector<Hinge> hinges;
  const double pitch = face.HasGaze() ? dofs[face.GazePitchDof()] : 0.0;
  for (int e = 0; e < static_cast<int>(face.rig.eyes.size()); ++e) {
    const EyeSpec& eye = face.rig.eyes[e];
    if (!eye.lid.valid()) continue;
    const double blink = dofs[face.LidDof(e)];
    const Eigen::Vector3d c = eye.centre;
    const Eigen::Vector3d inner = face.neutral.col(eye.lid.inner), outer = face.neutral.col(eye.lid.outer);
    if ((outer - inner).norm() == 0.0) continue;
    const Eigen::Vector3d a = (outer - inner) / (outer - inner).norm();
    const Eigen::Vector3d du = face.neutral.col(eye.lid.upper) - c, dl = face.neutral.col(eye.lid.lower) - c;
    const Eigen::Vector3d u = du - du.dot(a) * a, l = dl - dl.dot(a) * a;
    if (u.norm() == 0.0 || l.norm() == 0.0) continue;
    const double delta_phi = std::atan2(u.cross(l).dot(a), u.dot(l));
    if (delta_phi == 0.0 || !std::isfinite(delta_phi)) continue;
    // The eye's turn −pitch about +x, as a turn about the hinge: −pitch a.x.
    const double eye_turn = -pitch * a.x();
    const double lower_turn = eye.lid.lower_follow * eye_turn;
    const double shut = delta_phi + std::copysign(eye.lid.shut_past_deg * kDeg, delta_phi);
    const double upper_turn = (1.0 - blink) * eye.lid.upper_follow * eye_turn + blink * (shut + lower_turn);
    const double away = delta_phi > 0.0 ? -1.0 : 1.0;  // from the upper margin, toward the brow
    const double t_inner = (inner - c).dot(a), t_outer = (outer - c).dot(a);
    const LidDepth depth = LidDepthOf(face, eye);
    hinges.push_back({c, a, u, away, upper_turn, t_inner, t_outer, depth, 20.0 * kDeg, 50.0 * kDeg});
    hinges.push_back({c, a, l, -away, lower_turn, t_inner, t_outer, depth, 12.0 * kDeg, 35.0 * kDeg});
  }
  auto step = [](double x, double e0, double e1) {
    const double s = std::min(1.0, std::max(0.0, (x - e0) / (e1 - e0)));
    return s * s * (3.0 - 2.0 * s);
  };
  positions->resize(3, n);
  for (int v = 0; v < n; ++v) {
    const Eigen::Vector3d p0 = face.neutral.col(v);
    const Eigen::Vector3d pt = jaw.pivot + Rotate(jaw.axis, face.jaw_weights[v] * theta, p0 - jaw.pivot);
    Eigen::Vector3d p = pt;
    for (size_t mi = 0; mi < face.rig.muscles.size(); ++mi) {
      p += dofs[static_cast<Eigen::Index>(mi)] * UnitDisplacement(face.rig.muscles[mi], pt);
    }
    for (const Hinge& h : hinges) {
      if (h.angle == 0.0) continue;
      const Eigen::Vector3d d = p0 - h.c;
      if (d.z() < 0.0) continue;
      const double t = (d.dot(h.a) - h.t_inner) / (h.t_outer - h.t_inner);
      const Eigen::Vector3d o = d - d.dot(h.a) * h.a;
      const double phi = h.away * std::atan2(h.margin.cross(o).dot(h.a), h.margin.dot(o));  // away from the fissure
      const double w = step(t, 0.0, 0.3) * step(1.0 - t, 0.0, 0.3) * step(phi, -6.0 * kDeg, -2.0 * kDeg) *
                       (1.0 - step(phi, h.outer_full, h.outer_zero)) *
                       (1.0 - step(d.norm(), h.depth.full, h.depth.zero));
      if (w > 0.0) p = h.c + Eigen::AngleAxisd(h.angle * w, h.a) * (p - h.c);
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
