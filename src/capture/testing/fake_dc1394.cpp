#include "capture/testing/fake_dc1394.h"

#include <cstring>

namespace facecap {

struct FakeDc1394Ops::Cam {
  FakeDc1394Camera config;
  State state;
  std::unique_ptr<dc1394camera_t> handle;  // valid while open
  std::vector<dc1394video_frame_t> frames;
  std::vector<std::vector<std::uint8_t>> images;
  std::vector<bool> out;  // ring buffer slots held by the user
  int next_frame = 0;
  std::size_t next_slot = 0;
  std::chrono::steady_clock::time_point start;

  double Fps() const {
    switch (state.rate) {
      case DC1394_FRAMERATE_15:
        return 15;
      case DC1394_FRAMERATE_30:
        return 30;
      case DC1394_FRAMERATE_60:
        return 60;
      case DC1394_FRAMERATE_120:
        return 120;
      case DC1394_FRAMERATE_240:
        return 240;
      case DC1394_FRAMERATE_7_5:
        return 7.5;
      case DC1394_FRAMERATE_3_75:
        return 3.75;
      default:
        return 1.875;
    }
  }
};

FakeDc1394Ops::FakeDc1394Ops(FakeDc1394Bus bus) : bus_(std::move(bus)) {
  for (const auto& c : bus_.cameras) {
    auto cam = std::make_unique<Cam>();
    cam->config = c;
    cams_.push_back(std::move(cam));
  }
}

FakeDc1394Ops::~FakeDc1394Ops() = default;

FakeDc1394Ops::Cam* FakeDc1394Ops::Find(dc1394camera_t* camera) {
  for (auto& c : cams_) {
    if (c->handle.get() == camera && camera) return c.get();
  }
  return nullptr;
}

FakeDc1394Ops::State FakeDc1394Ops::state(std::uint64_t guid) const {
  std::lock_guard lock(mutex_);
  for (const auto& c : cams_) {
    if (c->config.guid == guid) return c->state;
  }
  return {};
}

int FakeDc1394Ops::contexts_open() const {
  std::lock_guard lock(mutex_);
  return contexts_;
}
int FakeDc1394Ops::lists_open() const {
  std::lock_guard lock(mutex_);
  return lists_;
}
int FakeDc1394Ops::cameras_open() const {
  std::lock_guard lock(mutex_);
  return cameras_;
}

std::uint64_t FakeDc1394Ops::TimestampUs(std::uint64_t guid, int frame) const {
  std::lock_guard lock(mutex_);
  for (const auto& c : cams_) {
    if (c->config.guid == guid) {
      return bus_.base_us + static_cast<std::uint64_t>(c->config.offset_us) +
             static_cast<std::uint64_t>(frame * (1e6 / c->Fps()));
    }
  }
  return 0;
}

dc1394_t* FakeDc1394Ops::New() {
  std::lock_guard lock(mutex_);
  if (bus_.no_subsystem) return nullptr;
  ++contexts_;
  // dc1394_t is opaque: any unique non-null address serves as the handle.
  return reinterpret_cast<dc1394_t*>(&context_token_);
}

void FakeDc1394Ops::Free(dc1394_t*) {
  std::lock_guard lock(mutex_);
  --contexts_;
}

dc1394error_t FakeDc1394Ops::CameraEnumerate(dc1394_t* context, dc1394camera_list_t** list) {
  std::lock_guard lock(mutex_);
  if (!context) return DC1394_INVALID_ARGUMENT_VALUE;
  if (bus_.enumerate_error != DC1394_SUCCESS) return bus_.enumerate_error;
  auto* l = new dc1394camera_list_t;
  l->num = static_cast<std::uint32_t>(cams_.size());
  l->ids = cams_.empty() ? nullptr : new dc1394camera_id_t[cams_.size()];
  for (std::size_t i = 0; i < cams_.size(); ++i) {
    l->ids[i].guid = cams_[i]->config.guid;
    l->ids[i].unit = 0;
  }
  *list = l;
  ++lists_;
  return DC1394_SUCCESS;
}

void FakeDc1394Ops::CameraFreeList(dc1394camera_list_t* list) {
  std::lock_guard lock(mutex_);
  if (!list) return;
  delete[] list->ids;
  delete list;
  --lists_;
}

dc1394camera_t* FakeDc1394Ops::CameraNew(dc1394_t* context, std::uint64_t guid) {
  std::lock_guard lock(mutex_);
  if (!context) return nullptr;
  for (auto& c : cams_) {
    if (c->config.guid != guid) continue;
    if (c->config.cannot_open || c->handle) return nullptr;
    c->handle = std::make_unique<dc1394camera_t>();
    std::memset(c->handle.get(), 0, sizeof(dc1394camera_t));
    c->handle->guid = guid;
    c->handle->vendor = c->config.vendor.data();
    c->handle->model = c->config.model.data();
    c->handle->iidc_version = DC1394_IIDC_VERSION_1_31;
    c->state = State{};
    c->state.open = true;
    ++cameras_;
    return c->handle.get();
  }
  return nullptr;  // dc1394_camera_new: no camera with that GUID
}

void FakeDc1394Ops::CameraFree(dc1394camera_t* camera) {
  std::lock_guard lock(mutex_);
  if (Cam* c = Find(camera)) {
    c->handle.reset();
    c->state.open = false;
    --cameras_;
  }
}

dc1394error_t FakeDc1394Ops::VideoGetSupportedModes(dc1394camera_t* camera, dc1394video_modes_t* modes) {
  std::lock_guard lock(mutex_);
  Cam* c = Find(camera);
  if (!c) return DC1394_CAMERA_NOT_INITIALIZED;
  modes->num = static_cast<std::uint32_t>(c->config.modes.size());
  for (std::size_t i = 0; i < c->config.modes.size(); ++i) modes->modes[i] = c->config.modes[i];
  return DC1394_SUCCESS;
}

dc1394error_t FakeDc1394Ops::VideoGetSupportedFramerates(dc1394camera_t* camera, dc1394video_mode_t,
                                                         dc1394framerates_t* rates) {
  std::lock_guard lock(mutex_);
  Cam* c = Find(camera);
  if (!c) return DC1394_CAMERA_NOT_INITIALIZED;
  rates->num = static_cast<std::uint32_t>(c->config.rates.size());
  for (std::size_t i = 0; i < c->config.rates.size(); ++i) rates->framerates[i] = c->config.rates[i];
  return DC1394_SUCCESS;
}

dc1394error_t FakeDc1394Ops::VideoSetOperationMode(dc1394camera_t* camera, dc1394operation_mode_t mode) {
  std::lock_guard lock(mutex_);
  Cam* c = Find(camera);
  if (!c) return DC1394_CAMERA_NOT_INITIALIZED;
  c->state.operation = mode;
  return DC1394_SUCCESS;
}

dc1394error_t FakeDc1394Ops::VideoSetIsoSpeed(dc1394camera_t* camera, dc1394speed_t speed) {
  std::lock_guard lock(mutex_);
  Cam* c = Find(camera);
  if (!c) return DC1394_CAMERA_NOT_INITIALIZED;
  if (speed > DC1394_ISO_SPEED_400 && c->state.operation != DC1394_OPERATION_MODE_1394B) {
    return DC1394_INVALID_ISO_SPEED;
  }
  c->state.speed = speed;
  return DC1394_SUCCESS;
}

dc1394error_t FakeDc1394Ops::VideoSetMode(dc1394camera_t* camera, dc1394video_mode_t mode) {
  std::lock_guard lock(mutex_);
  Cam* c = Find(camera);
  if (!c) return DC1394_CAMERA_NOT_INITIALIZED;
  bool ok = false;
  for (auto m : c->config.modes) ok |= m == mode;
  if (!ok) return DC1394_INVALID_VIDEO_MODE;
  c->state.mode = mode;
  return DC1394_SUCCESS;
}

dc1394error_t FakeDc1394Ops::VideoSetFramerate(dc1394camera_t* camera, dc1394framerate_t rate) {
  std::lock_guard lock(mutex_);
  Cam* c = Find(camera);
  if (!c) return DC1394_CAMERA_NOT_INITIALIZED;
  bool ok = false;
  for (auto r : c->config.rates) ok |= r == rate;
  if (!ok) return DC1394_INVALID_FRAMERATE;
  c->state.rate = rate;
  return DC1394_SUCCESS;
}

dc1394error_t FakeDc1394Ops::FeatureSetMode(dc1394camera_t* camera, dc1394feature_t feature,
                                            dc1394feature_mode_t mode) {
  std::lock_guard lock(mutex_);
  Cam* c = Find(camera);
  if (!c) return DC1394_CAMERA_NOT_INITIALIZED;
  if (c->config.feature_error != DC1394_SUCCESS) return c->config.feature_error;
  c->state.features[feature] = mode;
  return DC1394_SUCCESS;
}

dc1394error_t FakeDc1394Ops::CaptureSetup(dc1394camera_t* camera, std::uint32_t buffers, std::uint32_t) {
  std::lock_guard lock(mutex_);
  Cam* c = Find(camera);
  if (!c) return DC1394_CAMERA_NOT_INITIALIZED;
  if (c->state.capturing) return DC1394_CAPTURE_IS_RUNNING;
  if (c->config.setup_error != DC1394_SUCCESS) return c->config.setup_error;
  if (c->state.mode != DC1394_VIDEO_MODE_640x480_YUV422) return DC1394_INVALID_VIDEO_MODE;
  c->frames.assign(buffers, dc1394video_frame_t{});
  c->images.assign(buffers, std::vector<std::uint8_t>(std::size_t{640} * 480 * 2));
  c->out.assign(buffers, false);
  c->next_slot = 0;
  c->next_frame = 0;
  c->state.capturing = true;
  return DC1394_SUCCESS;
}

dc1394error_t FakeDc1394Ops::CaptureStop(dc1394camera_t* camera) {
  std::lock_guard lock(mutex_);
  Cam* c = Find(camera);
  if (!c) return DC1394_CAMERA_NOT_INITIALIZED;
  if (!c->state.capturing) return DC1394_CAPTURE_IS_NOT_SET;
  c->state.capturing = false;
  c->frames.clear();
  c->images.clear();
  return DC1394_SUCCESS;
}

dc1394error_t FakeDc1394Ops::VideoSetTransmission(dc1394camera_t* camera, dc1394switch_t on) {
  std::lock_guard lock(mutex_);
  Cam* c = Find(camera);
  if (!c) return DC1394_CAMERA_NOT_INITIALIZED;
  c->state.transmitting = on == DC1394_ON;
  if (c->state.transmitting) c->start = std::chrono::steady_clock::now();
  return DC1394_SUCCESS;
}

dc1394error_t FakeDc1394Ops::CaptureDequeue(dc1394camera_t* camera, dc1394capture_policy_t policy,
                                            dc1394video_frame_t** frame) {
  std::lock_guard lock(mutex_);
  *frame = nullptr;
  Cam* c = Find(camera);
  if (!c) return DC1394_CAMERA_NOT_INITIALIZED;
  if (!c->state.capturing) return DC1394_CAPTURE_IS_NOT_SET;
  if (c->config.fail_after_frames >= 0 && c->state.delivered >= c->config.fail_after_frames) {
    return c->config.fail_error;
  }
  if (!c->state.transmitting) return DC1394_SUCCESS;
  int k = c->next_frame;
  while (c->config.dropped_frames.count(k)) ++k;
  const double period_s = 1.0 / c->Fps();
  if (c->config.realtime && policy == DC1394_CAPTURE_POLICY_POLL &&
      std::chrono::steady_clock::now() < c->start + std::chrono::duration<double>(k * period_s)) {
    return DC1394_SUCCESS;  // nothing yet
  }
  const std::size_t slot = c->next_slot;
  if (c->out[slot]) return DC1394_SUCCESS;  // ring full: the user holds every buffer
  c->next_slot = (slot + 1) % c->frames.size();
  c->next_frame = k + 1;
  auto& img = c->images[slot];
  for (int y = 0; y < 480; ++y) {
    for (int i = 0; i < 1280; ++i) img[static_cast<std::size_t>(y) * 1280 + i] = FakeDc1394Pattern(k, i, y);
  }
  dc1394video_frame_t& f = c->frames[slot];
  f = dc1394video_frame_t{};
  f.image = img.data();
  f.size[0] = 640;
  f.size[1] = 480;
  f.color_coding = DC1394_COLOR_CODING_YUV422;
  f.yuv_byte_order = DC1394_BYTE_ORDER_UYVY;
  f.data_depth = 8;
  f.stride = 1280;
  f.video_mode = c->state.mode;
  f.total_bytes = img.size();
  f.image_bytes = static_cast<std::uint32_t>(img.size());
  f.packet_size = 3840;
  f.packets_per_frame = 160;
  f.timestamp =
      bus_.base_us + static_cast<std::uint64_t>(c->config.offset_us) + static_cast<std::uint64_t>(k * period_s * 1e6);
  f.camera = camera;
  f.id = static_cast<std::uint32_t>(slot);
  f.allocated_image_bytes = img.size();
  c->out[slot] = true;
  ++c->state.delivered;
  *frame = &f;
  return DC1394_SUCCESS;
}

dc1394error_t FakeDc1394Ops::CaptureEnqueue(dc1394camera_t* camera, dc1394video_frame_t* frame) {
  std::lock_guard lock(mutex_);
  Cam* c = Find(camera);
  if (!c) return DC1394_CAMERA_NOT_INITIALIZED;
  if (!frame || frame->id >= c->out.size() || !c->out[frame->id]) return DC1394_INVALID_ARGUMENT_VALUE;
  c->out[frame->id] = false;
  return DC1394_SUCCESS;
}

}  // namespace facecap
