// One camera as the stereo sources see it: start streaming, dequeue frames with a timeout, stop.
// Implemented by the V4L2 and the IEEE-1394 cameras; PairedStereoSource runs one thread per
// CameraStream and pairs their frames.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "capture/frame.h"

namespace facecap {

// What a camera is and what it ended up delivering after negotiation.
struct CameraInfo {
  std::string device;  // "/dev/video0", "1394:0x0814436100a3b2c1"
  std::string name;    // card / vendor + model
  std::string driver;  // "uvcvideo", "libdc1394"
  std::string bus;     // bus_info / unit
  int width = 0;
  int height = 0;
  PixelFormat format = PixelFormat::kYuyv;  // what Dequeue returns
  std::string native_format;                // the device's own format ("YUYV", "MJPG", "YUV422")
  double fps = 0.0;                         // the rate the device settled on
  std::vector<std::string> warnings;        // settings that could not be made, with reasons
};

class CameraStream {
 public:
  virtual ~CameraStream() = default;
  // Opens and configures the device and starts streaming. Throws CaptureError.
  virtual void Start() = 0;
  // Stops streaming and releases the device; safe to call twice or after a failure.
  virtual void Stop() = 0;
  // The next frame, or nothing when none came within `timeout`. Throws CaptureError (e.g.
  // kUnplugged). Called from one thread at a time.
  virtual std::optional<CameraFrame> Dequeue(std::chrono::milliseconds timeout) = 0;
  virtual CameraInfo Info() const = 0;
  // Frames the device or driver lost (sequence gaps, error-flagged buffers), so far.
  virtual std::uint64_t DroppedFrames() const = 0;
};

// CLOCK_MONOTONIC now in ns (the clock V4L2 stamps with), for arrival-time fallbacks.
std::int64_t MonotonicNowNs();

}  // namespace facecap
