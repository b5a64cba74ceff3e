// One V4L2 camera (a UVC webcam, a capture card): format negotiation, manual exposure and white
// balance, memory-mapped streaming. Delivers 4:2:2 frames in the device's native byte order
// (YUYV / UYVY), grey as grey, and Motion-JPEG decoded to BGR through OpenCV.
//
// Timestamps are the driver's (struct v4l2_buffer.timestamp, CLOCK_MONOTONIC on current
// kernels), falling back to the arrival time when the driver gives none; sequence numbers are
// the driver's, and a gap in them counts as dropped frames. Every syscall goes through
// V4l2DeviceOps, so tests run this code against a fake device.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "capture/camera_stream.h"
#include "capture/internal/v4l2_device_ops.h"

namespace facecap {

class V4l2Camera final : public CameraStream {
 public:
  struct Options {
    int width = 640;
    int height = 480;
    double fps = 30.0;
    // Formats to try, in order, as V4L2 fourcc names; the first the device offers at
    // width×height is used.
    std::vector<std::string> formats = {"YUYV", "UYVY", "MJPG", "GREY"};
    bool manual_exposure = true;       // V4L2_CID_EXPOSURE_AUTO = V4L2_EXPOSURE_MANUAL
    bool manual_white_balance = true;  // V4L2_CID_AUTO_WHITE_BALANCE = 0
    int buffer_count = 4;              // mmap buffers requested (the driver may give more)
    void Check() const;                // throws InputError naming the field
  };

  // `ops` must outlive the camera (defaults to the real syscalls).
  V4l2Camera(std::string device, Options options, V4l2DeviceOps& ops = SystemV4l2Ops());
  ~V4l2Camera() override;
  V4l2Camera(const V4l2Camera&) = delete;
  V4l2Camera& operator=(const V4l2Camera&) = delete;

  // Opens, negotiates, maps buffers and starts streaming. CaptureError kinds: kNoDevice
  // (ENOENT/ENXIO), kDeviceBusy (EBUSY), kPermissionDenied, kUnsupportedFormat, kDriverError.
  void Start() override;
  void Stop() override;
  // kUnplugged on ENODEV; EAGAIN and error-flagged buffers are not errors (nothing / a drop).
  std::optional<CameraFrame> Dequeue(std::chrono::milliseconds timeout) override;
  CameraInfo Info() const override { return info_; }
  std::uint64_t DroppedFrames() const override { return dropped_.load(); }

  std::uint32_t fourcc() const { return fourcc_; }
  // Controls that could not be set, each with the reason (also in Info().warnings).
  const std::vector<std::string>& unset_controls() const { return unset_controls_; }

 private:
  struct Buffer {
    void* start = nullptr;
    std::size_t length = 0;
  };
  [[noreturn]] void Fail(const std::string& what, int err) const;
  void Negotiate();
  void SetRate();
  void SetControls();
  void MapBuffers();
  void Release();
  bool Convert(const std::uint8_t* data, std::size_t bytes, Image& out);

  std::string device_;
  Options options_;
  V4l2DeviceOps& ops_;
  int fd_ = -1;
  bool streaming_ = false;
  std::uint32_t fourcc_ = 0;
  int bytes_per_line_ = 0;
  std::vector<Buffer> buffers_;
  CameraInfo info_;
  std::vector<std::string> unset_controls_;
  std::optional<std::uint32_t> last_sequence_;
  std::atomic<std::uint64_t> dropped_{0};
};

}  // namespace facecap
