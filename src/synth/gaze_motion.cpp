#include "synth/gaze_motion.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <string>

#include "util/error.h"
#include "util/smoothstep.h"

namespace facecap {
namespace {

void CheckRange(const char* name, double value, double max, const char* range) {
  if (!(value >= 0.0 && value <= max)) throw InputError(std::string("gaze motion: ") + name + " must be in " + range);
}

// The minimum-jerk profile: 0 → 1 over u ∈ [0, 1], with zero velocity and acceleration at both ends.
double MinimumJerk(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
}

}  // namespace

void GazeMotionOptions::Check() const {
  if (!(start_s >= 0.0) || !std::isfinite(start_s)) throw InputError("gaze motion: start_s must be >= 0");
  CheckRange("max_yaw_deg", max_yaw_deg, 90.0, "[0, 90] degrees");
  CheckRange("max_pitch_deg", max_pitch_deg, 90.0, "[0, 90] degrees");
  if (!(min_fixation_s > 0.0) || !std::isfinite(min_fixation_s)) {
    throw InputError("gaze motion: min_fixation_s must be > 0");
  }
  if (!(max_fixation_s <= 60.0)) throw InputError("gaze motion: max_fixation_s must be <= 60 s");
  if (!(min_fixation_s <= max_fixation_s)) {
    throw InputError("gaze motion: min_fixation_s must be <= max_fixation_s");
  }
  if (!(saccade_speed_deg_s > 0.0) || !std::isfinite(saccade_speed_deg_s)) {
    throw InputError("gaze motion: saccade_speed_deg_s must be > 0");
  }
  CheckRange("min_saccade_s", min_saccade_s, 1.0, "[0, 1] s");
}

GazeMotion::GazeMotion(const GazeMotionOptions& options, std::uint64_t seed) : options_(options) {
  options_.Check();
  std::mt19937_64 rng(seed ^ 0x3c6ef372fe94f82bULL);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const auto saccade_s = [&](const Eigen::Vector2d& from, const Eigen::Vector2d& to) {
    return std::max(options_.min_saccade_s, (to - from).norm() / options_.saccade_speed_deg_s);
  };
  const Eigen::Vector2d ahead = Eigen::Vector2d::Zero();
  // Invariant at the top of the loop: the fixation at `at` from t can be held for min_fixation_s
  // and still return straight ahead by the end of the period (Check bounds the first one's needs).
  double t = 0.0;
  Eigen::Vector2d at = ahead;
  targets_.push_back(at);
  for (;;) {
    const double hold = options_.min_fixation_s + (options_.max_fixation_s - options_.min_fixation_s) * unit(rng);
    const double yaw = options_.max_yaw_deg * (2.0 * unit(rng) - 1.0);
    const double pitch = options_.max_pitch_deg * (2.0 * unit(rng) - 1.0);
    const Eigen::Vector2d next(yaw, pitch);
    const double to_next = saccade_s(at, next);
    const double arrive = t + hold + to_next;
    if (kPeriodS - arrive - saccade_s(next, ahead) >= options_.min_fixation_s) {
      fixations_.push_back({t, hold, to_next});
      targets_.push_back(next);
      at = next;
      t = arrive;
      continue;
    }
    // The last fixation: held until the saccade straight ahead arrives at the end of the period.
    const double home = saccade_s(at, ahead);
    fixations_.push_back({t, kPeriodS - t - home, home});
    targets_.push_back(ahead);
    break;
  }
}

Eigen::Vector2d GazeMotion::YawPitchAt(double t_s) const {
  if (!options_.enabled || !(t_s >= options_.start_s)) return Eigen::Vector2d::Zero();
  const double tau = std::fmod(t_s - options_.start_s, kPeriodS);
  // The last fixation starting at or before tau.
  const auto it = std::upper_bound(fixations_.begin(), fixations_.end(), tau,
                                   [](double v, const Fixation& f) { return v < f.start_s; });
  const size_t i = it == fixations_.begin() ? 0 : static_cast<size_t>(it - fixations_.begin()) - 1;
  const Fixation& f = fixations_[i];
  const double into_saccade = tau - f.start_s - f.hold_s;
  Eigen::Vector2d deg = targets_[i];
  if (into_saccade > 0.0) {
    const double s = f.saccade_s > 0.0 ? MinimumJerk(into_saccade / f.saccade_s) : 1.0;
    deg += s * (targets_[i + 1] - targets_[i]);
  }
  return deg * (std::numbers::pi / 180.0);
}

void BlinkMotionOptions::Check() const {
  const auto finite_non_negative = [](const char* name, double v) {
    if (!(v >= 0.0) || !std::isfinite(v)) throw InputError(std::string("blinks: ") + name + " must be >= 0");
  };
  finite_non_negative("start_s", start_s);
  finite_non_negative("close_s", close_s);
  finite_non_negative("closed_s", closed_s);
  finite_non_negative("open_s", open_s);
  if (!(min_interval_s > 0.0) || !(min_interval_s <= max_interval_s) || !(max_interval_s <= 60.0)) {
    throw InputError("blinks: the intervals must be 0 < min_interval_s <= max_interval_s <= 60 s");
  }
  if (!(BlinkS() > 0.0 && BlinkS() <= 2.0))
    throw InputError("blinks: a blink (close_s + closed_s + open_s) must last (0, 2] s");
}

BlinkMotion::BlinkMotion(const BlinkMotionOptions& options, std::uint64_t seed) : options_(options) {
  options_.Check();
  std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ULL ^ 0x5bd1e995ULL);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  // The first blink after an open interval, the last one ending before the period does (so the
  // repetition starts open, as the first period does).
  for (double t = 0.0;;) {
    t += options_.min_interval_s + (options_.max_interval_s - options_.min_interval_s) * unit(rng);
    if (t + options_.BlinkS() >= kPeriodS) break;
    onsets_.push_back(t);
    t += options_.BlinkS();
  }
}

double BlinkMotion::ClosureAt(double t_s) const {
  if (!options_.enabled || !(t_s >= options_.start_s) || onsets_.empty()) return 0.0;
  const double tau = std::fmod(t_s - options_.start_s, kPeriodS);
  const auto it = std::upper_bound(onsets_.begin(), onsets_.end(), tau);
  if (it == onsets_.begin()) return 0.0;
  const double u = tau - *(it - 1);  // into the last blink that started
  const BlinkMotionOptions& o = options_;
  if (u < o.close_s) return Smoothstep(u, 0.0, o.close_s);
  if (u < o.close_s + o.closed_s) return 1.0;
  if (u < o.BlinkS()) return 1.0 - Smoothstep(u - o.close_s - o.closed_s, 0.0, o.open_s);
  return 0.0;
}

std::vector<double> BlinkMotion::OnsetsIn(double t0_s, double t1_s) const {
  std::vector<double> out;
  if (!options_.enabled || onsets_.empty()) return out;
  const double first_period = std::floor(std::max(0.0, t0_s - options_.start_s) / kPeriodS);
  for (double p = first_period;; ++p) {
    const double base = options_.start_s + p * kPeriodS;
    if (base >= t1_s) break;
    for (double onset : onsets_) {
      const double t = base + onset;
      if (t >= t0_s && t < t1_s) out.push_back(t);
    }
  }
  return out;
}

}  // namespace facecap
