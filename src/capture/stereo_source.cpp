#include "capture/stereo_source.h"

#include <time.h>

#include <sstream>

#include "capture/camera_stream.h"

namespace facecap {

std::string SourceStats::OneLine() const {
  std::ostringstream s;
  s << frames << " pairs; dropped L " << dropped_left << " R " << dropped_right << "; unpaired L " << unpaired_left
    << " R " << unpaired_right << "; overrun " << overrun;
  if (skipped_corrupt > 0) s << "; corrupt skipped " << skipped_corrupt;
  s << "; skew last " << static_cast<double>(last_skew_ns) / 1e6 << " ms, |mean| " << mean_abs_skew_ns / 1e6
    << " ms, max " << static_cast<double>(max_abs_skew_ns) / 1e6 << " ms";
  return s.str();
}

std::int64_t MonotonicNowNs() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
}

}  // namespace facecap
