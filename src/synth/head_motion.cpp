#include "synth/head_motion.h"

#include <cmath>
#include <numbers>
#include <random>

#include "util/error.h"

namespace facecap {

void HeadMotionOptions::Check() const {
  if (!(max_rotation_deg >= 0.0 && max_rotation_deg <= 90.0)) {
    throw InputError("head motion: max_rotation_deg must be in [0, 90]");
  }
  if (!(max_translation_mm >= 0.0) || !std::isfinite(max_translation_mm)) {
    throw InputError("head motion: max_translation_mm must be >= 0");
  }
  if (!(min_period_s > 0.0 && min_period_s <= max_period_s) || !std::isfinite(max_period_s)) {
    throw InputError("head motion: periods must satisfy 0 < min_period_s <= max_period_s");
  }
}

HeadMotion::HeadMotion(const HeadMotionOptions& options, std::uint64_t seed) : options_(options) {
  options_.Check();
  std::mt19937_64 rng(seed ^ 0x6a09e667f3bcc909ULL);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (auto& component : waves_) {
    double total = 0.0;
    for (Wave& w : component) {
      w.weight = 0.2 + unit(rng);
      const double period = options_.min_period_s + (options_.max_period_s - options_.min_period_s) * unit(rng);
      w.omega = 2.0 * std::numbers::pi / period;
      w.phase = 2.0 * std::numbers::pi * unit(rng);
      total += w.weight;
    }
    for (Wave& w : component) w.weight /= total;
  }
}

std::array<double, 6> HeadMotion::ComponentsAt(double t_s) const {
  std::array<double, 6> out{};
  if (!options_.enabled) return out;
  const double rot = options_.max_rotation_deg * std::numbers::pi / 180.0;
  for (int c = 0; c < 6; ++c) {
    double s = 0.0;
    for (const Wave& w : waves_[c]) s += w.weight * std::sin(w.omega * t_s + w.phase);
    out[c] = s * (c < 3 ? rot : options_.max_translation_mm);
  }
  return out;
}

Eigen::Isometry3d HeadMotion::MotionAt(double t_s) const {
  const std::array<double, 6> c = ComponentsAt(t_s);
  Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
  m.linear() = (Eigen::AngleAxisd(c[2], Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(c[1], Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(c[0], Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  m.translation() = Eigen::Vector3d(c[3], c[4], c[5]);
  return m;
}

}  // namespace facecap
