// A paced, seekable stereo source over frames addressed by index: any random-access recording
// (a session, two image folders, two videos) and the synthetic sources (synth/synth_source.h)
// are delivered through it. Frames come at `fps` of wall time; when the consumer falls behind,
// the frames it missed are skipped (counted as overrun) rather than delivered late, as a live
// camera would lose them. Each delivered frame is stamped with the steady clock
// (CLOCK_MONOTONIC, MonotonicNowNs) at the moment it became available, keeping the pair's own
// skew.
//
// Thread use: one consumer thread calls Next(); Seek(), SetPaused() and the getters may be
// called from any thread (atomics).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include "capture/stereo_source.h"

namespace facecap {

class IndexedStereoSource final : public StereoSource {
 public:
  // Fills the frame with index `i` (0 ≤ i < count); false, or an InputError saying why, when it
  // cannot be read (the frame is skipped and reported through TakeNotices()).
  using Fetch = std::function<bool(std::int64_t i, StereoFrame* frame)>;
  struct Options {
    double fps = 30.0;
    bool loop = true;      // start over after the last frame; else AtEnd()
    bool realtime = true;  // pace at fps; false: as fast as Next() is called
    void Check() const;    // throws InputError naming the field
  };

  IndexedStereoSource(std::int64_t count, Fetch fetch, SourceInfo info, Options options);

  void Start() override;
  void Stop() override {}
  std::optional<StereoFrame> Next(std::chrono::milliseconds timeout) override;
  bool AtEnd() const override;
  SourceInfo Info() const override { return info_; }
  SourceStats Stats() const override;
  std::vector<std::string> TakeNotices() override;

  // The next frame delivered is `frame` (clamped to the range); pacing restarts there.
  void Seek(std::int64_t frame);
  void SetPaused(bool paused);
  bool paused() const { return paused_; }
  std::int64_t position() const { return position_; }  // index of the last frame delivered
  std::int64_t length() const { return count_; }
  double fps() const { return options_.fps; }

 private:
  std::int64_t count_;
  Fetch fetch_;
  SourceInfo info_;
  Options options_;
  std::atomic<std::int64_t> seek_to_{-1};
  std::atomic<bool> paused_{false};
  std::atomic<std::int64_t> position_{-1};
  bool started_ = false;
  bool was_running_ = false;
  std::int64_t origin_frame_ = 0;  // frame index due at origin_ns_
  std::int64_t origin_ns_ = 0;
  std::int64_t next_ = 0;  // unwrapped index of the next frame to deliver
  std::int64_t sequence_ = 0;
  mutable std::mutex mutex_;  // stats_ and notices_
  SourceStats stats_;
  std::vector<std::string> notices_;
};

}  // namespace facecap
