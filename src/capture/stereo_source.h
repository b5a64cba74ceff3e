// The stereo source interface: anything that delivers StereoFrames — two live cameras (V4L2,
// IEEE-1394), a recorded session, two image folders, two video files, or the synthetic
// performer. The capture worker (capture_worker.h) drives one on a thread; tests and the CLI can
// call it directly.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "capture/frame.h"

namespace facecap {

struct SourceInfo {
  std::string kind;                  // "v4l2", "dc1394", "session", "images", "videos", "synthetic"
  std::string description;           // one line for a status bar ("V4L2 /dev/video0 + /dev/video2 …")
  std::vector<std::string> cameras;  // device / file per camera, left then right
  int width = 0;
  int height = 0;
  PixelFormat format = PixelFormat::kYuyv;
  double fps = 0.0;
  bool live = false;                  // a live device (frames are lost if not taken in time)
  std::int64_t frame_count = -1;      // known length of a file source, -1 for live sources
  std::vector<std::string> warnings;  // e.g. controls that could not be set
};

struct SourceStats {
  std::uint64_t frames = 0;        // pairs delivered by Next()
  std::uint64_t dropped_left = 0;  // lost by the left camera / driver
  std::uint64_t dropped_right = 0;
  std::uint64_t unpaired_left = 0;  // arrived but found no partner
  std::uint64_t unpaired_right = 0;
  std::uint64_t overrun = 0;          // pairs discarded because Next() was not called in time
  std::uint64_t skipped_corrupt = 0;  // file sources: unreadable frames skipped
  std::int64_t last_skew_ns = 0;
  double mean_abs_skew_ns = 0.0;
  std::int64_t max_abs_skew_ns = 0;
  std::string OneLine() const;
};

class StereoSource {
 public:
  virtual ~StereoSource() = default;
  // Opens devices / files and starts delivering. Throws CaptureError (or InputError for bad
  // files) with a message naming the device or file.
  virtual void Start() = 0;
  // Stops and releases everything; idempotent.
  virtual void Stop() = 0;
  // The next pair; nothing when none is ready within `timeout` or the source has ended
  // (AtEnd()). Throws CaptureError when a device fails (unplugged, driver error).
  virtual std::optional<StereoFrame> Next(std::chrono::milliseconds timeout) = 0;
  // True once a finite source has delivered its last frame.
  virtual bool AtEnd() const { return false; }
  virtual SourceInfo Info() const = 0;
  virtual SourceStats Stats() const = 0;
  // Messages about non-fatal problems since the last call (a corrupt frame skipped, …).
  virtual std::vector<std::string> TakeNotices() { return {}; }
};

}  // namespace facecap
