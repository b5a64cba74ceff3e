// The values of the last few seconds and their quantiles, for a live read-out: the status bar's
// frame-to-face latency. A whole run's histogram (latency_histogram.h) keeps the start-up's slow
// frames (the full mesh drawn before the reduced one is ready) in its p99 for minutes; this shows
// what the window does now. Hand-written: a deque and nth_element, no library needed.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <deque>
#include <utility>
#include <vector>

namespace facecap {

class RecentValues {
 public:
  explicit RecentValues(std::int64_t window_ns) : window_ns_(window_ns) {}

  // Adds a value observed at t_ns (non-decreasing) and forgets those older than the window.
  // A non-finite value is not a duration and is not kept.
  void Add(std::int64_t t_ns, double value) {
    if (std::isfinite(value)) values_.emplace_back(t_ns, value);
    Expire(t_ns);
  }
  // Forgets the values observed at or before now_ns − window.
  void Expire(std::int64_t now_ns) {
    while (!values_.empty() && values_.front().first <= now_ns - window_ns_) values_.pop_front();
  }
  // The q-quantile (0 < q ≤ 1) of the values kept, by the same rank rule as LatencyHistogram
  // (the ⌊q·(n−1)⌋+1-th smallest); 0 when none are kept.
  double Quantile(double q) const {
    if (values_.empty()) return 0.0;
    scratch_.clear();
    for (const auto& [t, v] : values_) scratch_.push_back(v);
    const auto n = scratch_.size();
    const auto k = std::min(static_cast<std::size_t>(std::clamp(q, 0.0, 1.0) * static_cast<double>(n - 1)), n - 1);
    std::nth_element(scratch_.begin(), scratch_.begin() + static_cast<std::ptrdiff_t>(k), scratch_.end());
    return scratch_[k];
  }
  std::size_t size() const { return values_.size(); }
  std::int64_t window_ns() const { return window_ns_; }
  void Clear() { values_.clear(); }

 private:
  std::int64_t window_ns_;
  std::deque<std::pair<std::int64_t, double>> values_;
  mutable std::vector<double> scratch_;
};

}  // namespace facecap
