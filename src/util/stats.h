// Small statistics over samples, shared by the modules that summarise a take.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

namespace facecap {

// The q-quantile (0 ≤ q ≤ 1) of `v`, linearly interpolated between order statistics; 0 for none.
inline double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = std::clamp(q, 0.0, 1.0) * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

}  // namespace facecap
