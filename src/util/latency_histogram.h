// A fixed-bin histogram of durations for the status bar and the --measure report: 0.1 ms bins
// up to 1 s (anything longer lands in the last bin), so percentiles over a ten-minute run cost
// constant memory and time. Hand-written because it is a dozen lines and needs no library.
#pragma once

#include <array>
#include <cstdint>

namespace facecap {

class LatencyHistogram {
 public:
  static constexpr double kBinMs = 0.1;
  static constexpr int kBins = 10000;

  void Add(double ms) {
    int bin = ms <= 0.0 ? 0 : static_cast<int>(ms / kBinMs);
    if (bin >= kBins) bin = kBins - 1;
    ++bins_[bin];
    ++count_;
    if (ms > max_ms_) max_ms_ = ms;
  }
  // The upper edge of the bin holding the q-quantile (0 < q ≤ 1); 0 when empty.
  double Percentile(double q) const {
    if (count_ == 0) return 0.0;
    const auto rank = static_cast<std::uint64_t>(q * static_cast<double>(count_ - 1)) + 1;
    std::uint64_t seen = 0;
    for (int b = 0; b < kBins; ++b) {
      seen += bins_[b];
      if (seen >= rank) return (b + 1) * kBinMs;
    }
    return kBins * kBinMs;
  }
  std::uint64_t count() const { return count_; }
  double max_ms() const { return max_ms_; }
  void Clear() { *this = LatencyHistogram(); }

 private:
  std::array<std::uint32_t, kBins> bins_{};
  std::uint64_t count_ = 0;
  double max_ms_ = 0.0;
};

}  // namespace facecap
