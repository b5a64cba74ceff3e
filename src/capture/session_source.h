// A recorded session as a stereo source: replays the frames bit-identically, in order, either
// as fast as they are taken or paced by their recorded timestamps. Damaged frames are skipped
// and reported through TakeNotices(); what opening recovered is in report().
#pragma once

#include <chrono>
#include <filesystem>
#include <memory>
#include <utility>

#include "capture/session_reader.h"
#include "capture/stereo_source.h"

namespace facecap {

class SessionSource final : public StereoSource {
 public:
  struct Options {
    bool realtime = false;  // pace by the recorded timestamps
    bool loop = false;      // start over after the last frame
  };

  // Opens the session (InputError if it is not one).
  SessionSource(std::filesystem::path folder, Options options);
  explicit SessionSource(std::filesystem::path folder) : SessionSource(std::move(folder), Options{}) {}

  void Start() override;
  void Stop() override {}
  std::optional<StereoFrame> Next(std::chrono::milliseconds timeout) override;
  bool AtEnd() const override { return !options_.loop && next_ >= reader_->size(); }
  SourceInfo Info() const override;
  SourceStats Stats() const override { return stats_; }
  std::vector<std::string> TakeNotices() override { return std::exchange(notices_, {}); }

  const SessionReader& reader() const { return *reader_; }

 private:
  std::unique_ptr<SessionReader> reader_;
  Options options_;
  std::size_t next_ = 0;
  bool have_origin_ = false;
  std::int64_t first_timestamp_ns_ = 0;
  std::chrono::steady_clock::time_point start_wall_;
  SourceStats stats_;
  std::vector<std::string> notices_;
};

}  // namespace facecap
