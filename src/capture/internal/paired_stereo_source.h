// A StereoSource made of two free-running cameras: one thread per camera dequeues frames, a
// FramePairer matches them by timestamp, complete pairs wait in a small buffer for Next().
// The first camera error (unplugged, driver failure) stops both threads and is rethrown by
// Next(). Used by the V4L2 and the IEEE-1394 sources.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "capture/camera_stream.h"
#include "capture/capture_error.h"
#include "capture/frame_pairer.h"
#include "capture/stereo_source.h"

namespace facecap {

class PairedStereoSource : public StereoSource {
 public:
  struct Options {
    FramePairer::Options pairing;                    // period_ns from the requested fps
    std::size_t max_ready = 4;                       // pairs buffered for Next()
    std::chrono::milliseconds dequeue_timeout{100};  // per-camera wait (bounds Stop latency)
    void Check() const;
  };

  // Takes ownership of both cameras. `kind` names the backend in SourceInfo ("v4l2").
  PairedStereoSource(std::unique_ptr<CameraStream> left, std::unique_ptr<CameraStream> right, Options options,
                     std::string kind);
  ~PairedStereoSource() override;

  void Start() override;
  void Stop() override;
  std::optional<StereoFrame> Next(std::chrono::milliseconds timeout) override;
  SourceInfo Info() const override;
  SourceStats Stats() const override;

 private:
  void Run(CameraSide side);

  std::unique_ptr<CameraStream> cameras_[2];
  Options options_;
  std::string kind_;
  std::thread threads_[2];
  std::atomic<bool> stop_{false};
  std::atomic<bool> started_{false};

  mutable std::mutex mutex_;
  std::condition_variable ready_cv_;
  FramePairer pairer_;
  std::deque<StereoFrame> ready_;
  std::uint64_t delivered_ = 0;
  std::uint64_t overrun_ = 0;
  std::optional<CaptureError> error_;
};

}  // namespace facecap
