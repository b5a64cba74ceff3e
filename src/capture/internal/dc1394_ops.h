// The libdc1394 (IEEE-1394 / IIDC) calls the 1394 backend makes, behind an interface, so the
// real backend logic runs in tests against a fake (testing/fake_dc1394.h) that returns real
// dc1394 structures and dc1394error_t codes. Each method has the library function's meaning and
// ownership rules (the list from CameraEnumerate is freed with CameraFreeList, a camera from
// CameraNew with CameraFree, a dequeued frame is given back with CaptureEnqueue).
#pragma once

#include <dc1394/dc1394.h>

#include <string>

namespace facecap {

class Dc1394Ops {
 public:
  virtual ~Dc1394Ops() = default;
  virtual dc1394_t* New() = 0;  // nullptr when there is no 1394 subsystem
  virtual void Free(dc1394_t* context) = 0;
  virtual dc1394error_t CameraEnumerate(dc1394_t* context, dc1394camera_list_t** list) = 0;
  virtual void CameraFreeList(dc1394camera_list_t* list) = 0;
  virtual dc1394camera_t* CameraNew(dc1394_t* context, std::uint64_t guid) = 0;
  virtual void CameraFree(dc1394camera_t* camera) = 0;
  virtual dc1394error_t VideoGetSupportedModes(dc1394camera_t* camera, dc1394video_modes_t* modes) = 0;
  virtual dc1394error_t VideoGetSupportedFramerates(dc1394camera_t* camera, dc1394video_mode_t mode,
                                                    dc1394framerates_t* rates) = 0;
  virtual dc1394error_t VideoSetOperationMode(dc1394camera_t* camera, dc1394operation_mode_t mode) = 0;
  virtual dc1394error_t VideoSetIsoSpeed(dc1394camera_t* camera, dc1394speed_t speed) = 0;
  virtual dc1394error_t VideoSetMode(dc1394camera_t* camera, dc1394video_mode_t mode) = 0;
  virtual dc1394error_t VideoSetFramerate(dc1394camera_t* camera, dc1394framerate_t rate) = 0;
  virtual dc1394error_t FeatureSetMode(dc1394camera_t* camera, dc1394feature_t feature, dc1394feature_mode_t mode) = 0;
  virtual dc1394error_t CaptureSetup(dc1394camera_t* camera, std::uint32_t buffers, std::uint32_t flags) = 0;
  virtual dc1394error_t CaptureStop(dc1394camera_t* camera) = 0;
  virtual dc1394error_t VideoSetTransmission(dc1394camera_t* camera, dc1394switch_t on) = 0;
  virtual dc1394error_t CaptureDequeue(dc1394camera_t* camera, dc1394capture_policy_t policy,
                                       dc1394video_frame_t** frame) = 0;
  virtual dc1394error_t CaptureEnqueue(dc1394camera_t* camera, dc1394video_frame_t* frame) = 0;
};

// The real library.
Dc1394Ops& SystemDc1394Ops();

// dc1394_error_get_string, as a std::string.
std::string Dc1394ErrorText(dc1394error_t error);

}  // namespace facecap
