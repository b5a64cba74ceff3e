#include "capture/session_source.h"

#include <thread>
#include <utility>

namespace facecap {

SessionSource::SessionSource(std::filesystem::path folder, Options options)
    : reader_(std::make_unique<SessionReader>(std::move(folder))), options_(options) {
  notices_ = reader_->report().problems;
}

void SessionSource::Start() {
  next_ = 0;
  have_origin_ = false;
}

std::optional<StereoFrame> SessionSource::Next(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    if (next_ >= reader_->size()) {
      if (!options_.loop || reader_->size() == 0) return std::nullopt;
      next_ = 0;
      have_origin_ = false;
    }
    if (options_.realtime) {
      const std::int64_t t = reader_->frames()[next_].timestamp_ns;
      if (!have_origin_) {
        have_origin_ = true;
        first_timestamp_ns_ = t;
        start_wall_ = std::chrono::steady_clock::now();
      }
      const auto due = start_wall_ + std::chrono::nanoseconds(t - first_timestamp_ns_);
      if (due > deadline) {
        std::this_thread::sleep_until(deadline);
        return std::nullopt;
      }
      std::this_thread::sleep_until(due);
    }
    std::string problem;
    std::optional<StereoFrame> frame = reader_->Read(next_++, &problem);
    if (frame) {
      ++stats_.frames;
      stats_.last_skew_ns = frame->skew_ns();
      return frame;
    }
    ++stats_.skipped_corrupt;
    notices_.push_back(problem);
  }
}

SourceInfo SessionSource::Info() const {
  const SessionMetadata& m = reader_->metadata();
  SourceInfo info;
  info.kind = "session";
  info.cameras = {m.cameras[0].device, m.cameras[1].device};
  info.width = m.width;
  info.height = m.height;
  info.format = m.pixel_format;
  info.fps = m.fps;
  info.frame_count = static_cast<std::int64_t>(reader_->size());
  info.description = "session " + reader_->folder().string() + " (" + reader_->report().OneLine() + ")";
  info.warnings = reader_->report().problems;
  return info;
}

}  // namespace facecap
