#include "capture/indexed_source.h"

#include <algorithm>
#include <cmath>
#include <thread>
#include <utility>

#include "capture/camera_stream.h"
#include "util/error.h"

namespace facecap {

void IndexedStereoSource::Options::Check() const {
  if (!(fps > 0.0) || !std::isfinite(fps)) {
    throw InputError("source fps: " + std::to_string(fps) + " is not a positive frame rate");
  }
}

IndexedStereoSource::IndexedStereoSource(std::int64_t count, Fetch fetch, SourceInfo info, Options options)
    : count_(count), fetch_(std::move(fetch)), info_(std::move(info)), options_(options) {
  options_.Check();
  if (count_ <= 0) throw InputError(info_.description + ": the source has no frames");
  if (!fetch_) throw InputError(info_.description + ": no frame reader given");
  info_.fps = options_.fps;
  info_.frame_count = count_;
}

void IndexedStereoSource::Start() {
  started_ = true;
  next_ = 0;
  origin_frame_ = 0;
  origin_ns_ = MonotonicNowNs();
}

bool IndexedStereoSource::AtEnd() const { return !options_.loop && next_ >= count_; }

void IndexedStereoSource::Seek(std::int64_t frame) { seek_to_ = std::clamp<std::int64_t>(frame, 0, count_ - 1); }

void IndexedStereoSource::SetPaused(bool paused) { paused_ = paused; }

SourceStats IndexedStereoSource::Stats() const {
  const std::lock_guard lock(mutex_);
  return stats_;
}

std::vector<std::string> IndexedStereoSource::TakeNotices() {
  const std::lock_guard lock(mutex_);
  return std::exchange(notices_, {});
}

std::optional<StereoFrame> IndexedStereoSource::Next(std::chrono::milliseconds timeout) {
  if (!started_) Start();
  const double period_ns = 1e9 / options_.fps;
  bool show_now = false;
  if (const std::int64_t s = seek_to_.exchange(-1); s >= 0) {
    next_ = s;
    show_now = true;  // a seek shows its frame at once, paused or not
  }
  const bool paused = paused_;
  if (paused && !show_now) {
    std::this_thread::sleep_for(std::min(timeout, std::chrono::milliseconds(10)));
    return std::nullopt;
  }
  if (paused || show_now || !was_running_) {
    // Pacing restarts from here after a seek or a pause.
    origin_frame_ = next_;
    origin_ns_ = MonotonicNowNs();
  }
  was_running_ = !paused;
  if (!options_.loop && next_ >= count_) return std::nullopt;
  if (options_.realtime && !show_now) {
    const auto due_ns =
        origin_ns_ + static_cast<std::int64_t>(std::llround(static_cast<double>(next_ - origin_frame_) * period_ns));
    std::int64_t now = MonotonicNowNs();
    if (now < due_ns) {
      const std::int64_t wait_ns =
          std::min<std::int64_t>(due_ns - now, std::chrono::duration_cast<std::chrono::nanoseconds>(timeout).count());
      std::this_thread::sleep_for(std::chrono::nanoseconds(wait_ns));
      now = MonotonicNowNs();
      if (now < due_ns) return std::nullopt;
    }
    // Behind by whole frames: those frames are lost, as a camera's would be.
    const auto late = static_cast<std::int64_t>(static_cast<double>(now - due_ns) / period_ns);
    if (late > 0) {
      next_ += late;
      const std::lock_guard lock(mutex_);
      stats_.overrun += static_cast<std::uint64_t>(late);
    }
    if (!options_.loop && next_ >= count_) return std::nullopt;
  }
  const std::int64_t index = options_.loop ? next_ % count_ : next_;
  ++next_;
  StereoFrame frame;
  std::string why;
  bool read = false;
  try {
    read = fetch_(index, &frame);
  } catch (const InputError& e) {
    why = e.what();
  }
  if (!read) {
    const std::lock_guard lock(mutex_);
    ++stats_.skipped_corrupt;
    notices_.push_back(info_.description + ": frame " + std::to_string(index) + " could not be read (" +
                       (why.empty() ? std::string("no reason given") : why) + ") and was skipped");
    return std::nullopt;
  }
  // Stamp with the steady clock now, keeping the pair's own skew.
  const std::int64_t now = MonotonicNowNs();
  const std::int64_t skew = frame.right.timestamp_ns - frame.left.timestamp_ns;
  frame.left.timestamp_ns = now;
  frame.right.timestamp_ns = now + skew;
  frame.sequence = static_cast<std::uint64_t>(sequence_++);
  position_ = index;
  const std::lock_guard lock(mutex_);
  ++stats_.frames;
  stats_.last_skew_ns = skew;
  const double n = static_cast<double>(stats_.frames);
  stats_.mean_abs_skew_ns += (std::abs(static_cast<double>(skew)) - stats_.mean_abs_skew_ns) / n;
  stats_.max_abs_skew_ns = std::max<std::int64_t>(stats_.max_abs_skew_ns, std::llabs(skew));
  return frame;
}

}  // namespace facecap
