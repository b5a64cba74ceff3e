#include "capture/frame_pairer.h"

#include <cmath>
#include <cstdlib>
#include <sstream>

#include "util/error.h"

namespace facecap {

void FramePairer::Options::Check() const {
  if (period_ns <= 0) throw InputError("FramePairer::Options.period_ns: must be > 0");
  if (!(tolerance_periods > 0.0) || tolerance_periods >= 1.0) {
    throw InputError("FramePairer::Options.tolerance_periods: must be in (0, 1), got " +
                     std::to_string(tolerance_periods));
  }
  if (max_pending < 2) throw InputError("FramePairer::Options.max_pending: must be >= 2");
}

std::string FramePairer::Stats::OneLine() const {
  std::ostringstream s;
  s << pairs << " pairs, unpaired left " << unpaired_left << " right " << unpaired_right << ", skew mean "
    << mean_skew_ns / 1e6 << " ms (|mean| " << mean_abs_skew_ns / 1e6 << " ms, max "
    << static_cast<double>(max_abs_skew_ns) / 1e6 << " ms)";
  return s.str();
}

FramePairer::FramePairer() : FramePairer(Options{}) {}

FramePairer::FramePairer(Options options) : options_(options) {
  options_.Check();
  tolerance_ns_ =
      static_cast<std::int64_t>(std::llround(options_.tolerance_periods * static_cast<double>(options_.period_ns)));
}

void FramePairer::Push(CameraSide side, CameraFrame frame) {
  auto& queue = pending_[Index(side)];
  // Cameras deliver in order; a frame older than the newest one held is a driver glitch and is
  // kept in timestamp order so the matching below stays valid.
  auto pos = queue.end();
  while (pos != queue.begin() && std::prev(pos)->timestamp_ns > frame.timestamp_ns) --pos;
  queue.insert(pos, std::move(frame));
  Match();
  while (queue.size() > options_.max_pending) DropOldest(Index(side));
}

void FramePairer::DropOldest(int side) {
  pending_[side].pop_front();
  if (side == 0) {
    ++stats_.unpaired_left;
  } else {
    ++stats_.unpaired_right;
  }
}

void FramePairer::Match() {
  auto& left = pending_[0];
  auto& right = pending_[1];
  while (!left.empty() && !right.empty()) {
    const bool left_first = left.front().timestamp_ns <= right.front().timestamp_ns;
    const int a = left_first ? 0 : 1;  // the side whose head is older
    const auto& queue_a = pending_[a];
    const auto& head_b = pending_[1 - a].front();
    const std::int64_t d = head_b.timestamp_ns - queue_a.front().timestamp_ns;  // >= 0
    if (d > tolerance_ns_) {
      DropOldest(a);  // no partner for it within the tolerance: its partner was dropped
      continue;
    }
    if (queue_a.size() > 1 && std::llabs(queue_a[1].timestamp_ns - head_b.timestamp_ns) < d) {
      DropOldest(a);  // the next frame of the same camera is the better match
      continue;
    }
    StereoFrame pair;
    pair.left = std::move(left.front());
    pair.right = std::move(right.front());
    left.pop_front();
    right.pop_front();
    pair.sequence = next_sequence_++;
    const std::int64_t skew = pair.skew_ns();
    ++stats_.pairs;
    stats_.last_skew_ns = skew;
    stats_.max_abs_skew_ns = std::max<std::int64_t>(stats_.max_abs_skew_ns, std::llabs(skew));
    sum_skew_ += static_cast<double>(skew);
    sum_abs_skew_ += std::fabs(static_cast<double>(skew));
    stats_.mean_skew_ns = sum_skew_ / static_cast<double>(stats_.pairs);
    stats_.mean_abs_skew_ns = sum_abs_skew_ / static_cast<double>(stats_.pairs);
    ready_.push_back(std::move(pair));
  }
}

std::optional<StereoFrame> FramePairer::Pop() {
  if (ready_.empty()) return std::nullopt;
  StereoFrame pair = std::move(ready_.front());
  ready_.pop_front();
  return pair;
}

void FramePairer::Flush() {
  stats_.unpaired_left += pending_[0].size();
  stats_.unpaired_right += pending_[1].size();
  pending_[0].clear();
  pending_[1].clear();
}

}  // namespace facecap
