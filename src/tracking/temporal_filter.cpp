#include "tracking/temporal_filter.h"

#include <cmath>
#include <numbers>

#include "util/error.h"

namespace facecap {
namespace {

double Alpha(double cutoff_hz, double dt) {
  const double tau = 1.0 / (2.0 * std::numbers::pi * cutoff_hz);
  return 1.0 / (1.0 + tau / dt);
}

}  // namespace

void FilterOptions::Validate() const {
  if (window < 1) throw InputError("filter: window must be >= 1");
  if (!(min_cutoff_hz > 0.0 && derivative_cutoff_hz > 0.0 && beta >= 0.0)) {
    throw InputError("filter: One-Euro cut-offs must be > 0 and beta >= 0");
  }
}

MarkerFilter::MarkerFilter(int markers, const FilterOptions& options)
    : options_(options), states_(static_cast<size_t>(markers)) {
  options_.Validate();
}

void MarkerFilter::Reset() {
  for (State& s : states_) s = State{};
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
    }
  }
  return out;
}

}  // namespace facecap
