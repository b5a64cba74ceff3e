// A fake V4L2 driver behind V4l2DeviceOps, for tests: it answers the ioctls the V4L2 backend
// makes with real v4l2 structures and the errno codes real drivers use — ENOENT for a missing
// node, EBUSY on open, EINVAL ending enumerations and for unsupported controls, EAGAIN when no
// buffer is ready, ENODEV after an unplug — and delivers frames with sequence numbers (with
// configurable gaps = dropped frames), monotonic timestamps with deterministic jitter, and a
// known pixel pattern (FakeV4l2Pattern) so tests can check the bytes.
// Thread-safe: one camera thread per fake device at a time, several devices at once.
#pragma once

#include <linux/videodev2.h>

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "capture/internal/v4l2_device_ops.h"

namespace facecap {

struct FakeV4l2Format {
  std::uint32_t fourcc = V4L2_PIX_FMT_YUYV;
  std::string description = "YUYV 4:2:2";
  std::vector<std::pair<int, int>> sizes = {{640, 480}, {320, 240}};
  std::vector<int> fps = {30, 60};
};

struct FakeV4l2DeviceConfig {
  std::string card = "Fake Camera";
  std::string driver = "fakecam";
  std::string bus = "fake-0";
  std::vector<FakeV4l2Format> formats = {FakeV4l2Format{}};
  bool capture_capable = true;                   // false: a metadata node
  int open_errno = 0;                            // e.g. EBUSY, EACCES: open fails with it
  std::set<std::uint32_t> unsupported_controls;  // VIDIOC_S_CTRL fails with EINVAL
  bool rate_settable = true;                     // false: VIDIOC_S_PARM fails with ENOTTY
  std::int64_t start_ns = 1'000'000'000;         // timestamp of sequence 0
  std::int64_t offset_ns = 0;                    // constant added to every timestamp (camera skew)
  std::int64_t jitter_ns = 0;                    // uniform in [-jitter, +jitter], deterministic
  std::uint32_t seed = 1;
  std::set<std::uint32_t> dropped_sequences;  // sequence numbers the sensor never delivers
  std::set<std::uint32_t> error_sequences;    // delivered with V4L2_BUF_FLAG_ERROR
  int unplug_after = -1;                      // ENODEV once this many frames were delivered
  int eagain_every = 0;                       // every n-th VIDIOC_DQBUF fails with EAGAIN (0: never)
  bool realtime = false;                      // frames become ready at the frame rate in wall time
  bool driver_timestamps = true;              // false: V4L2_BUF_FLAG_TIMESTAMP_UNKNOWN and a zero time
  std::vector<std::uint8_t> mjpeg_frame;      // the payload delivered for V4L2_PIX_FMT_MJPEG
};

// Byte `i` of row `y` of the frame with `sequence` for uncompressed fake formats.
inline std::uint8_t FakeV4l2Pattern(std::uint32_t sequence, int i, int y) {
  return static_cast<std::uint8_t>((i * 3 + y * 5 + static_cast<int>(sequence) * 7) & 0xFF);
}

class FakeV4l2Ops final : public V4l2DeviceOps {
 public:
  FakeV4l2Ops();
  ~FakeV4l2Ops() override;

  void AddDevice(const std::string& path, FakeV4l2DeviceConfig config);
  // From now on every call on the device fails with ENODEV (as after pulling the cable).
  void Unplug(const std::string& path);

  // What the code under test left the device in.
  struct State {
    bool open = false;
    bool streaming = false;
    std::uint32_t fourcc = 0;
    int width = 0;
    int height = 0;
    double fps = 0;
    std::map<std::uint32_t, std::int32_t> controls;
    std::size_t buffers = 0;
    int mapped = 0;  // buffers currently mmap'ed
    int opens = 0;   // successful opens so far
  };
  State state(const std::string& path) const;
  // Timestamp the fake gives `sequence` (for checking pairing and skew).
  std::int64_t TimestampOf(const std::string& path, std::uint32_t sequence) const;

  int Open(const std::string& path, int flags) override;
  int Close(int fd) override;
  int Ioctl(int fd, unsigned long request, void* arg) override;
  void* Mmap(std::size_t length, int prot, int flags, int fd, off_t offset) override;
  int Munmap(void* address, std::size_t length) override;
  int Poll(pollfd* fds, nfds_t count, int timeout_ms) override;
  std::vector<std::string> ListDevices() override;

 private:
  struct Device;
  Device* Find(int fd);
  mutable std::mutex mutex_;  // guards the maps
  std::map<std::string, std::unique_ptr<Device>> devices_;
  std::map<int, Device*> fds_;
  int next_fd_ = 1000;
};

}  // namespace facecap
