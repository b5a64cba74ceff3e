// Pairs the frames of two free-running cameras into stereo pairs by nearest timestamp.
//
// Each camera delivers frames in its own order, with jitter, and may drop frames. A left and a
// right frame form a pair when their timestamps differ by at most `tolerance_periods` frame
// periods (half a period by default) and no later frame of the earlier camera would match
// better. A frame with no partner within the tolerance is unpaired (counted per side): its
// partner was dropped. The pairer holds no threads and no clock; feed it from any thread under
// your own lock. Timestamps in nanoseconds on one clock for both cameras.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>

#include "capture/frame.h"

namespace facecap {

enum class CameraSide { kLeft = 0, kRight = 1 };

class FramePairer {
 public:
  struct Options {
    std::int64_t period_ns = 33'333'333;  // nominal frame period (1 / fps)
    double tolerance_periods = 0.5;       // max |t_right - t_left| for a pair, in periods
    std::size_t max_pending = 16;         // frames kept per side waiting for a partner
    // Throws InputError naming the field when out of range.
    void Check() const;
  };

  struct Stats {
    std::uint64_t pairs = 0;
    std::uint64_t unpaired_left = 0;  // left frames whose right partner never came
    std::uint64_t unpaired_right = 0;
    std::int64_t last_skew_ns = 0;  // t_right - t_left of the latest pair
    std::int64_t max_abs_skew_ns = 0;
    double mean_skew_ns = 0.0;  // signed mean of t_right - t_left
    double mean_abs_skew_ns = 0.0;
    std::string OneLine() const;
  };

  explicit FramePairer(Options options);
  FramePairer();

  void Push(CameraSide side, CameraFrame frame);
  // The next complete pair, oldest first; `sequence` counts pairs from 0.
  std::optional<StereoFrame> Pop();
  // End of stream: every frame still waiting is counted as unpaired and discarded.
  void Flush();
  // Frames waiting for a partner on one side.
  std::size_t Pending(CameraSide side) const { return pending_[Index(side)].size(); }
  const Stats& stats() const { return stats_; }
  const Options& options() const { return options_; }

 private:
  static int Index(CameraSide side) { return static_cast<int>(side); }
  void Match();
  void DropOldest(int side);

  Options options_;
  std::int64_t tolerance_ns_;
  std::array<std::deque<CameraFrame>, 2> pending_;
  std::deque<StereoFrame> ready_;
  std::uint64_t next_sequence_ = 0;
  double sum_skew_ = 0.0;
  double sum_abs_skew_ = 0.0;
  Stats stats_;
};

}  // namespace facecap
