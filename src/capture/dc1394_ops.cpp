#include "capture/internal/dc1394_ops.h"

namespace facecap {
namespace {

class SystemOps final : public Dc1394Ops {
 public:
  dc1394_t* New() override { return dc1394_new(); }
  void Free(dc1394_t* c) override { dc1394_free(c); }
  dc1394error_t CameraEnumerate(dc1394_t* c, dc1394camera_list_t** l) override { return dc1394_camera_enumerate(c, l); }
  void CameraFreeList(dc1394camera_list_t* l) override { dc1394_camera_free_list(l); }
  dc1394camera_t* CameraNew(dc1394_t* c, std::uint64_t guid) override { return dc1394_camera_new(c, guid); }
  void CameraFree(dc1394camera_t* cam) override { dc1394_camera_free(cam); }
  dc1394error_t VideoGetSupportedModes(dc1394camera_t* cam, dc1394video_modes_t* m) override {
    return dc1394_video_get_supported_modes(cam, m);
  }
  dc1394error_t VideoGetSupportedFramerates(dc1394camera_t* cam, dc1394video_mode_t mode,
                                            dc1394framerates_t* r) override {
    return dc1394_video_get_supported_framerates(cam, mode, r);
  }
  dc1394error_t VideoSetOperationMode(dc1394camera_t* cam, dc1394operation_mode_t m) override {
    return dc1394_video_set_operation_mode(cam, m);
  }
  dc1394error_t VideoSetIsoSpeed(dc1394camera_t* cam, dc1394speed_t s) override {
    return dc1394_video_set_iso_speed(cam, s);
  }
  dc1394error_t VideoSetMode(dc1394camera_t* cam, dc1394video_mode_t m) override {
    return dc1394_video_set_mode(cam, m);
  }
  dc1394error_t VideoSetFramerate(dc1394camera_t* cam, dc1394framerate_t r) override {
    return dc1394_video_set_framerate(cam, r);
  }
  dc1394error_t FeatureSetMode(dc1394camera_t* cam, dc1394feature_t f, dc1394feature_mode_t m) override {
    return dc1394_feature_set_mode(cam, f, m);
  }
  dc1394error_t CaptureSetup(dc1394camera_t* cam, std::uint32_t n, std::uint32_t flags) override {
    return dc1394_capture_setup(cam, n, flags);
  }
  dc1394error_t CaptureStop(dc1394camera_t* cam) override { return dc1394_capture_stop(cam); }
  dc1394error_t VideoSetTransmission(dc1394camera_t* cam, dc1394switch_t on) override {
    return dc1394_video_set_transmission(cam, on);
  }
  dc1394error_t CaptureDequeue(dc1394camera_t* cam, dc1394capture_policy_t p, dc1394video_frame_t** f) override {
    return dc1394_capture_dequeue(cam, p, f);
  }
  dc1394error_t CaptureEnqueue(dc1394camera_t* cam, dc1394video_frame_t* f) override {
    return dc1394_capture_enqueue(cam, f);
  }
};

}  // namespace

Dc1394Ops& SystemDc1394Ops() {
  static SystemOps ops;
  return ops;
}

std::string Dc1394ErrorText(dc1394error_t error) {
  const char* s = dc1394_error_get_string(error);
  return s ? s : ("dc1394 error " + std::to_string(static_cast<int>(error)));
}

}  // namespace facecap
