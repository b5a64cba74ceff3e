#include "tracking/temporal_filter.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <utility>

#include "util/error.h"

namespace facecap {
namespace {

double Alpha(double cutoff_hz, double dt) {
  const double tau = 1.0 / (2.0 * std::numbers::pi * cutoff_hz);
  return 1.0 / (1.0 + tau / dt);
}

}  // namespace

const char* FilterKindName(FilterKind kind) {
  switch (kind) {
    case FilterKind::kNone:
      return "none";
    case FilterKind::kMovingAverage:
      return "mean";
    case FilterKind::kOneEuro:
      return "one-euro";
    case FilterKind::kImm:
      return "imm";
  }
  return "?";
}

FilterKind ParseFilterKind(const std::string& name) {
  for (FilterKind k : {FilterKind::kNone, FilterKind::kMovingAverage, FilterKind::kOneEuro, FilterKind::kImm}) {
    if (name == FilterKindName(k)) return k;
  }
  throw InputError("filter: unknown kind '" + name + "' (choose imm, one-euro, mean or none)");
}

void FilterOptions::Validate() const {
  if (window < 1) throw InputError("filter: window must be >= 1");
  if (!(min_cutoff_hz > 0.0 && derivative_cutoff_hz > 0.0 && beta >= 0.0)) {
    throw InputError("filter: One-Euro cut-offs must be > 0 and beta >= 0");
  }
  const std::pair<const char*, double> imm[] = {
      {"process noise", process_noise}, {"still noise", still_noise},
      {"switch rate", switch_rate_hz},  {"measurement noise", measurement_noise_mm},
      {"noise scale", noise_scale},     {"outlier gate", outlier_gate}};
  for (const auto& [name, v] : imm) {
    if (!(v > 0.0 && std::isfinite(v))) {
      throw InputError(std::string("filter: the IMM ") + name + " must be finite and > 0, not " + std::to_string(v));
    }
  }
}

MarkerFilter::MarkerFilter(int markers, const FilterOptions& options)
    : options_(options),
      states_(static_cast<size_t>(markers)),
      noise_var_(Eigen::Matrix3Xd::Constant(3, markers, options.measurement_noise_mm * options.measurement_noise_mm)) {
  options_.Validate();
}

void MarkerFilter::Reset() {
  for (State& s : states_) s = State{};
}

void MarkerFilter::SetMeasurementNoise(const Eigen::Matrix3Xd& axis_rms_mm) {
  if (axis_rms_mm.cols() != noise_var_.cols()) {
    throw InputError("filter: noise for " + std::to_string(axis_rms_mm.cols()) + " markers, " +
                     std::to_string(noise_var_.cols()) + " expected");
  }
  const double fallback = options_.measurement_noise_mm * options_.measurement_noise_mm;
  for (Eigen::Index j = 0; j < axis_rms_mm.cols(); ++j) {
    for (int a = 0; a < 3; ++a) {
      const double rms = axis_rms_mm(a, j) * options_.noise_scale;
      // No axis is trusted below a tenth of the default σ: a spread of 0 (noise-free imported
      // data) would freeze its filter. Negative or not finite: unknown, the default σ.
      noise_var_(a, j) = std::isfinite(rms) && rms >= 0.0 ? std::max(rms * rms, 0.01 * fallback) : fallback;
    }
  }
}

Eigen::Matrix3Xd MarkerFilter::Filter(const Eigen::Matrix3Xd& positions, double dt) {
  if (positions.cols() != static_cast<Eigen::Index>(states_.size())) {
    throw InputError("filter: marker count changed");
  }
  if (!(dt > 0.0)) throw InputError("filter: time step must be > 0");
  Eigen::Matrix3Xd out = positions;
  for (size_t j = 0; j < states_.size(); ++j) {
    State& s = states_[j];
    const Eigen::Vector3d p = positions.col(static_cast<Eigen::Index>(j));
    if (!p.allFinite()) {
      s = State{};  // restart when the marker returns
      continue;
    }
    switch (options_.kind) {
      case FilterKind::kNone:
        break;
      case FilterKind::kMovingAverage: {
        s.window.push_back(p);
        while (static_cast<int>(s.window.size()) > options_.window) s.window.pop_front();
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        for (const Eigen::Vector3d& q : s.window) sum += q;
        out.col(static_cast<Eigen::Index>(j)) = sum / static_cast<double>(s.window.size());
        break;
      }
      case FilterKind::kOneEuro: {
        if (!s.primed) {
          s.primed = true;
          s.x = p;
          s.dx.setZero();
          break;
        }
        const Eigen::Vector3d raw_dx = (p - s.x) / dt;
        const double ad = Alpha(options_.derivative_cutoff_hz, dt);
        s.dx = ad * raw_dx + (1.0 - ad) * s.dx;
        const double cutoff = options_.min_cutoff_hz + options_.beta * s.dx.norm();
        const double a = Alpha(cutoff, dt);
        s.x = a * p + (1.0 - a) * s.x;
        out.col(static_cast<Eigen::Index>(j)) = s.x;
        break;
      }
      case FilterKind::kImm:
        out.col(static_cast<Eigen::Index>(j)) = ImmStep(noise_var_.col(static_cast<Eigen::Index>(j)), p, dt, &s);
        break;
    }
  }
  return out;
}

Eigen::Vector3d MarkerFilter::ImmStep(const Eigen::Vector3d& r, const Eigen::Vector3d& p, double dt, State* s) const {
  // Hand-written: two 2-state Kalman filters per axis and their mixing (Bar-Shalom, Li &
  // Kirubarajan, "Estimation with Applications to Tracking and Navigation", §11.6.6); no library
  // we use has one.
  using Model = State::Model;
  if (!s->primed) {
    s->primed = true;
    for (Model& m : s->models) {
      m.x.setZero();
      m.x.row(0) = p.transpose();
      // The first sample is a measurement; the velocity is unknown (up to ~100 mm/s).
      for (int a = 0; a < 3; ++a) m.cov[a] << r[a], 0.0, 0.0, 1e4;
    }
    for (int a = 0; a < 3; ++a) s->models[0].cov[a](1, 1) = 0.0;  // the still model has no velocity
    s->probability = {0.5, 0.5};
    s->x = p;
    return p;
  }
  // Mixing: each model starts from the blend of both, weighted by how likely each is to have
  // turned into it since the last frame.
  // The two-state Markov chain switching at `switch_rate_hz` each way: over dt it has changed
  // state with probability (1 − e^(−2λ·dt)) / 2, which tends to 1/2 (forgotten), never above.
  const double change = 0.5 * (1.0 - std::exp(-2.0 * options_.switch_rate_hz * dt));
  const double transition[2][2] = {{1.0 - change, change}, {change, 1.0 - change}};
  double predicted[2];
  for (int to = 0; to < 2; ++to) {
    predicted[to] = transition[0][to] * s->probability[0] + transition[1][to] * s->probability[1];
  }
  std::array<Model, 2> mixed;
  for (int to = 0; to < 2; ++to) {
    double w[2];
    for (int from = 0; from < 2; ++from) {
      w[from] = predicted[to] > 0.0 ? transition[from][to] * s->probability[from] / predicted[to] : 0.5;
    }
    mixed[to].x = w[0] * s->models[0].x + w[1] * s->models[1].x;
    for (int a = 0; a < 3; ++a) {
      Eigen::Matrix2d c = Eigen::Matrix2d::Zero();
      for (int from = 0; from < 2; ++from) {
        const Eigen::Vector2d d = s->models[from].x.col(a) - mixed[to].x.col(a);
        c += w[from] * (s->models[from].cov[a] + d * d.transpose());
      }
      mixed[to].cov[a] = c;
    }
  }
  // Predict and update each model; its likelihood is that of the innovation on the 3 axes.
  Eigen::Matrix2d f[2];
  f[0] << 1.0, 0.0, 0.0, 0.0;  // still: the velocity is zero
  f[1] << 1.0, dt, 0.0, 1.0;   // moving: constant velocity
  Eigen::Matrix2d q[2];
  q[0] << options_.still_noise * dt, 0.0, 0.0, 0.0;
  const double qa = options_.process_noise;
  q[1] << qa * dt * dt * dt / 3.0, qa * dt * dt / 2.0, qa * dt * dt / 2.0, qa * dt;
  std::array<std::array<Eigen::Matrix2d, 3>, 2> predicted_cov;
  double surprise = std::numeric_limits<double>::infinity();  // the smaller NIS of the two models
  for (int m = 0; m < 2; ++m) {
    Model& model = mixed[m];
    model.x = f[m] * model.x;
    double nis = 0.0;
    for (int a = 0; a < 3; ++a) {
      predicted_cov[m][a] = f[m] * model.cov[a] * f[m].transpose() + q[m];
      const double innovation = p[a] - model.x(0, a);
      nis += innovation * innovation / (predicted_cov[m][a](0, 0) + r[a]);
    }
    surprise = std::min(surprise, nis);
  }
  // A sample that neither model expects (its normalised innovation squared, χ² with 3 degrees
  // of freedom, above outlier_gate) counts for less in proportion: a sticker half under a
  // passing hand, whose centroid slides with the hand's edge, moves the estimate only part of
  // the way (measured: the worst error while a hand passes the mouth, 9.0 → 6.0 mm).
  const double gate = options_.outlier_gate;
  const double inflate = surprise > gate ? surprise / gate : 1.0;
  double log_likelihood[2];
  for (int m = 0; m < 2; ++m) {
    Model& model = mixed[m];
    double ll = 0.0;
    for (int a = 0; a < 3; ++a) {
      Eigen::Matrix2d c = predicted_cov[m][a];
      const double innovation_var = c(0, 0) + inflate * r[a];
      const double innovation = p[a] - model.x(0, a);
      const Eigen::Vector2d gain = c.col(0) / innovation_var;
      model.x.col(a) += gain * innovation;
      c -= gain * c.row(0);
      model.cov[a] = 0.5 * (c + c.transpose());
      ll += -0.5 * (innovation * innovation / innovation_var + std::log(innovation_var));
    }
    log_likelihood[m] = ll;
  }
  const double top = std::max(log_likelihood[0], log_likelihood[1]);
  double weight[2], total = 0.0;
  for (int m = 0; m < 2; ++m) {
    weight[m] = predicted[m] * std::exp(log_likelihood[m] - top);
    total += weight[m];
  }
  // Neither model is ever ruled out: a probability pinned at 0 could not come back.
  for (int m = 0; m < 2; ++m) s->probability[m] = std::clamp(weight[m] / total, 1e-6, 1.0 - 1e-6);
  s->models = mixed;
  s->x = s->probability[0] * mixed[0].x.row(0).transpose() + s->probability[1] * mixed[1].x.row(0).transpose();
  return s->x;
}

}  // namespace facecap
