// A fake libdc1394 behind Dc1394Ops, for tests: a bus with IIDC cameras that answers with real
// dc1394 structures (dc1394camera_list_t, dc1394camera_t, dc1394video_modes_t,
// dc1394framerates_t, dc1394video_frame_t) and dc1394error_t codes. Injectable: no 1394
// subsystem (New() returns nullptr), enumeration failure, a camera that cannot be opened,
// missing modes / rates, features that refuse manual mode, no bandwidth at capture setup, and
// a capture failure after N frames (an unplug / bus reset). Frames are UYVY with a known
// pattern (FakeDc1394Pattern) and timestamps k × period (µs) on a clock shared by the bus.
#pragma once

#include <dc1394/dc1394.h>

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "capture/internal/dc1394_ops.h"

namespace facecap {

struct FakeDc1394Camera {
  std::uint64_t guid = 0x0814436100000001ULL;
  std::string vendor = "Fake Imaging";
  std::string model = "IIDC-640";
  std::vector<dc1394video_mode_t> modes = {DC1394_VIDEO_MODE_640x480_YUV422, DC1394_VIDEO_MODE_640x480_MONO8};
  std::vector<dc1394framerate_t> rates = {DC1394_FRAMERATE_15, DC1394_FRAMERATE_30};
  bool cannot_open = false;                      // CameraNew returns nullptr
  dc1394error_t feature_error = DC1394_SUCCESS;  // FeatureSetMode result
  dc1394error_t setup_error = DC1394_SUCCESS;    // CaptureSetup result (e.g. NO_BANDWIDTH)
  int fail_after_frames = -1;                    // CaptureDequeue fails after this many
  dc1394error_t fail_error = DC1394_FAILURE;
  std::set<int> dropped_frames;  // frame numbers the bus loses
  std::int64_t offset_us = 0;    // constant timestamp offset (skew)
  bool realtime = true;          // frames ready at the frame rate
};

struct FakeDc1394Bus {
  bool no_subsystem = false;  // New() returns nullptr
  dc1394error_t enumerate_error = DC1394_SUCCESS;
  std::uint64_t base_us = 1'700'000'000'000'000ULL;  // time of frame 0
  std::vector<FakeDc1394Camera> cameras;
};

inline std::uint8_t FakeDc1394Pattern(int frame, int i, int y) {
  return static_cast<std::uint8_t>((i + y * 3 + frame * 11) & 0xFF);
}

class FakeDc1394Ops final : public Dc1394Ops {
 public:
  explicit FakeDc1394Ops(FakeDc1394Bus bus);
  ~FakeDc1394Ops() override;

  struct State {
    bool open = false;
    dc1394video_mode_t mode = DC1394_VIDEO_MODE_160x120_YUV444;
    dc1394framerate_t rate = DC1394_FRAMERATE_1_875;
    dc1394speed_t speed = DC1394_ISO_SPEED_100;
    dc1394operation_mode_t operation = DC1394_OPERATION_MODE_LEGACY;
    std::map<dc1394feature_t, dc1394feature_mode_t> features;
    bool capturing = false;
    bool transmitting = false;
    int delivered = 0;
  };
  State state(std::uint64_t guid) const;
  int contexts_open() const;  // New() minus Free()
  int lists_open() const;     // CameraEnumerate minus CameraFreeList
  int cameras_open() const;   // CameraNew minus CameraFree
  std::uint64_t TimestampUs(std::uint64_t guid, int frame) const;

  dc1394_t* New() override;
  void Free(dc1394_t* context) override;
  dc1394error_t CameraEnumerate(dc1394_t* context, dc1394camera_list_t** list) override;
  void CameraFreeList(dc1394camera_list_t* list) override;
  dc1394camera_t* CameraNew(dc1394_t* context, std::uint64_t guid) override;
  void CameraFree(dc1394camera_t* camera) override;
  dc1394error_t VideoGetSupportedModes(dc1394camera_t* camera, dc1394video_modes_t* modes) override;
  dc1394error_t VideoGetSupportedFramerates(dc1394camera_t* camera, dc1394video_mode_t mode,
                                            dc1394framerates_t* rates) override;
  dc1394error_t VideoSetOperationMode(dc1394camera_t* camera, dc1394operation_mode_t mode) override;
  dc1394error_t VideoSetIsoSpeed(dc1394camera_t* camera, dc1394speed_t speed) override;
  dc1394error_t VideoSetMode(dc1394camera_t* camera, dc1394video_mode_t mode) override;
  dc1394error_t VideoSetFramerate(dc1394camera_t* camera, dc1394framerate_t rate) override;
  dc1394error_t FeatureSetMode(dc1394camera_t* camera, dc1394feature_t feature, dc1394feature_mode_t mode) override;
  dc1394error_t CaptureSetup(dc1394camera_t* camera, std::uint32_t buffers, std::uint32_t flags) override;
  dc1394error_t CaptureStop(dc1394camera_t* camera) override;
  dc1394error_t VideoSetTransmission(dc1394camera_t* camera, dc1394switch_t on) override;
  dc1394error_t CaptureDequeue(dc1394camera_t* camera, dc1394capture_policy_t policy,
                               dc1394video_frame_t** frame) override;
  dc1394error_t CaptureEnqueue(dc1394camera_t* camera, dc1394video_frame_t* frame) override;

 private:
  struct Cam;
  Cam* Find(dc1394camera_t* camera);
  mutable std::mutex mutex_;
  FakeDc1394Bus bus_;
  std::vector<std::unique_ptr<Cam>> cams_;
  int contexts_ = 0;
  int lists_ = 0;
  int cameras_ = 0;
  int context_token_ = 0;
};

}  // namespace facecap
