#include "muscle/muscle.h"

#include <cmath>
#include <numbers>

#include "util/error.h"

namespace facecap {
namespace {

constexpr double kHalfPi = std::numbers::pi / 2.0;

bool Finite(const Eigen::Vector3d& v) { return v.allFinite(); }

// Derivative of the paper radial factor with respect to D.
double PaperRadialDerivative(double d, double rs, double rf) {
  if (d < rs) return std::sin(kHalfPi * (1.0 - d / rs)) * kHalfPi / rs;
  return -std::sin(kHalfPi * (d - rs) / (rf - rs)) * kHalfPi / (rf - rs);
}

double WatersRadialDerivative(double d, double rs, double rf) {
  if (d < rs) return 0.0;
  return -std::sin(kHalfPi * (d - rs) / (rf - rs)) * kHalfPi / (rf - rs);
}

double EllipsoidRadialDerivative(double rho, double s) {
  if (rho < s) return std::sin(kHalfPi * (1.0 - rho / s)) * kHalfPi / s;
  return -std::sin(kHalfPi * (rho - s) / (1.0 - s)) * kHalfPi / (1.0 - s);
}

}  // namespace

double PaperRadialFactor(double d, double rs, double rf) {
  if (d < rs) return std::cos(kHalfPi * (1.0 - d / rs));
  if (d <= rf) return std::cos(kHalfPi * (d - rs) / (rf - rs));
  return 0.0;
}

double WatersRadialFactor(double d, double rs, double rf) {
  if (d < rs) return 1.0;
  if (d <= rf) return std::cos(kHalfPi * (d - rs) / (rf - rs));
  return 0.0;
}

double EllipsoidRadialFactor(double rho, double s) {
  if (rho < s) return std::cos(kHalfPi * (1.0 - rho / s));
  if (rho <= 1.0) return std::cos(kHalfPi * (rho - s) / (1.0 - s));
  return 0.0;
}

void Muscle::Validate() const {
  const std::string where = "muscle '" + name + "': ";
  if (name.empty()) throw InputError("a muscle has no name");
  if (!(std::isfinite(min) && std::isfinite(max) && min <= max)) {
    throw InputError(where + "bounds must be finite with min <= max (min " + std::to_string(min) + ", max " +
                     std::to_string(max) + ")");
  }
  if (type == MuscleType::kLinear) {
    if (!Finite(origin) || !Finite(insertion)) throw InputError(where + "origin/insertion not finite");
    if ((insertion - origin).norm() <= 0.0) {
      throw InputError(where + "origin and insertion coincide; the muscle has no direction");
    }
    if (!(zone_rad > 0.0 && zone_rad < kHalfPi)) {
      throw InputError(where + "zone angle must be in (0, 90) degrees, got " +
                       std::to_string(zone_rad * 180.0 / std::numbers::pi));
    }
    if (!(rs > 0.0 && rf > rs && std::isfinite(rf))) {
      throw InputError(where + "radii must satisfy 0 < rs < rf (rs " + std::to_string(rs) + ", rf " +
                       std::to_string(rf) + ")");
    }
  } else {
    if (!Finite(centre)) throw InputError(where + "centre not finite");
    if (!(semi_axes.allFinite() && semi_axes.minCoeff() > 0.0)) {
      throw InputError(where + "semi-axes must be finite and > 0");
    }
    if (!axes.allFinite() || !(axes * axes.transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-6)) {
      throw InputError(where + "axes must be an orthonormal basis (rows u, v, w)");
    }
    if (!(falloff_start > 0.0 && falloff_start < 1.0)) {
      throw InputError(where + "falloff_start must be in (0, 1), got " + std::to_string(falloff_start));
    }
  }
}

double Muscle::InfluenceRadius() const { return type == MuscleType::kLinear ? rf : semi_axes.maxCoeff(); }

PreparedMuscle::PreparedMuscle(const Muscle& m) : type_(m.type), profile_(m.profile) {
  if (m.type == MuscleType::kLinear) {
    anchor_ = m.origin;
    axis_ = (m.insertion - m.origin).normalized();
    cos_zone_ = std::cos(m.zone_rad);
    inv_one_minus_cos_ = 1.0 / (1.0 - cos_zone_);
    inv_cos_ = 1.0 / cos_zone_;
    rs_ = m.rs;
    rf_ = m.rf;
    rf2_ = m.rf * m.rf;
  } else {
    anchor_ = m.centre;
    axis_ = Eigen::Vector3d::UnitZ();
    axes_scaled_ = m.semi_axes.cwiseInverse().asDiagonal() * m.axes;
    s_ = m.falloff_start;
  }
}

Eigen::Vector3d PreparedMuscle::Displacement(const Eigen::Vector3d& p) const {
  return type_ == MuscleType::kLinear ? Linear(p, nullptr) : Ellipsoid(p, nullptr);
}

Eigen::Vector3d PreparedMuscle::Displacement(const Eigen::Vector3d& p, Eigen::Matrix3d* jac) const {
  if (jac) jac->setZero();
  return type_ == MuscleType::kLinear ? Linear(p, jac) : Ellipsoid(p, jac);
}

Eigen::Vector3d PreparedMuscle::Linear(const Eigen::Vector3d& p, Eigen::Matrix3d* jac) const {
  const Eigen::Vector3d q = p - anchor_;
  const double d2 = q.squaredNorm();
  if (!(d2 > 0.0) || d2 > rf2_) return Eigen::Vector3d::Zero();
  const double d = std::sqrt(d2);
  const Eigen::Vector3d n = q / d;
  const double cos_alpha = axis_.dot(n);
  if (cos_alpha < cos_zone_) return Eigen::Vector3d::Zero();
  if (profile_ == MuscleProfile::kPaper) {
    const double a = (cos_alpha - cos_zone_) * inv_one_minus_cos_;
    const double r = PaperRadialFactor(d, rs_, rf_);
    if (jac) {
      const Eigen::Vector3d grad_a = (axis_ - cos_alpha * n) * (inv_one_minus_cos_ / d);
      const double dr = PaperRadialDerivative(d, rs_, rf_);
      const Eigen::Matrix3d dn = (Eigen::Matrix3d::Identity() - n * n.transpose()) / d;
      *jac = -(n * (r * grad_a + a * dr * n).transpose() + a * r * dn);
    }
    return -a * r * n;
  }
  const double a = 1.0 - cos_alpha * inv_cos_;
  const double r = WatersRadialFactor(d, rs_, rf_);
  if (jac) {
    const Eigen::Vector3d grad_a = -(axis_ - cos_alpha * n) * (inv_cos_ / d);
    const double dr = WatersRadialDerivative(d, rs_, rf_);
    *jac = q * (r * grad_a + a * dr * n).transpose() + a * r * Eigen::Matrix3d::Identity();
  }
  return a * r * q;
}

Eigen::Vector3d PreparedMuscle::Ellipsoid(const Eigen::Vector3d& p, Eigen::Matrix3d* jac) const {
  const Eigen::Vector3d e = anchor_ - p;
  const Eigen::Vector3d scaled = axes_scaled_ * (-e);
  const double rho = scaled.norm();
  if (!(rho > 0.0) || rho > 1.0) return Eigen::Vector3d::Zero();
  const double len = e.norm();
  const Eigen::Vector3d dir = e / len;
  const double r = EllipsoidRadialFactor(rho, s_);
  if (jac) {
    const Eigen::Vector3d grad_rho = axes_scaled_.transpose() * scaled / rho;
    const double dr = EllipsoidRadialDerivative(rho, s_);
    const Eigen::Matrix3d ddir = -(Eigen::Matrix3d::Identity() - dir * dir.transpose()) / len;
    *jac = dir * (dr * grad_rho).transpose() + r * ddir;
  }
  return r * dir;
}

Eigen::Vector3d UnitDisplacement(const Muscle& muscle, const Eigen::Vector3d& p) {
  return PreparedMuscle(muscle).Displacement(p);
}

Eigen::Vector3d UnitDisplacement(const Muscle& muscle, const Eigen::Vector3d& p, Eigen::Matrix3d* d_displacement_d_p) {
  return PreparedMuscle(muscle).Displacement(p, d_displacement_d_p);
}

bool InZone(const Muscle& muscle, const Eigen::Vector3d& p) {
  if (muscle.type == MuscleType::kLinear) {
    const Eigen::Vector3d q = p - muscle.origin;
    const double d = q.norm();
    if (!(d > 0.0) || d > muscle.rf) return false;
    const Eigen::Vector3d axis = (muscle.insertion - muscle.origin).normalized();
    return axis.dot(q / d) >= std::cos(muscle.zone_rad);
  }
  const double rho = (muscle.axes * (p - muscle.centre)).cwiseQuotient(muscle.semi_axes).norm();
  return rho > 0.0 && rho <= 1.0;
}

Muscle MirroredMuscle(const Muscle& muscle) {
  Muscle out = muscle;
  const Eigen::Vector3d flip(-1.0, 1.0, 1.0);
  out.origin = muscle.origin.cwiseProduct(flip);
  out.insertion = muscle.insertion.cwiseProduct(flip);
  out.centre = muscle.centre.cwiseProduct(flip);
  out.axes = muscle.axes * flip.asDiagonal();
  if (!muscle.mirror.empty()) {
    out.name = muscle.mirror;
    out.mirror = muscle.name;
  }
  return out;
}

}  // namespace facecap
