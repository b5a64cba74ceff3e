#include "capture/dc1394_stereo_source.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <optional>
#include <thread>

#include "capture/capture_error.h"

namespace facecap {
namespace {

std::string GuidText(std::uint64_t guid) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "0x%016llx", static_cast<unsigned long long>(guid));
  return buf;
}

const char* kNoBusAdvice =
    "IEEE-1394: libdc1394 found no FireWire subsystem (no 1394 controller, the firewire-ohci "
    "kernel module not loaded, or no access to /dev/fw*); connect the cameras, or use a V4L2, "
    "session or file source";

// The dc1394 context and the cameras found on the bus, shared by the two cameras of a rig.
class Dc1394Bus {
 public:
  explicit Dc1394Bus(Dc1394Ops& ops) : ops_(ops) {}
  ~Dc1394Bus() {
    if (context_) ops_.Free(context_);
  }
  Dc1394Bus(const Dc1394Bus&) = delete;
  Dc1394Bus& operator=(const Dc1394Bus&) = delete;

  Dc1394Ops& ops() { return ops_; }

  // Opens the context and enumerates once; returns the context.
  dc1394_t* Open() {
    std::lock_guard lock(mutex_);
    if (context_) return context_;
    dc1394_t* context = ops_.New();
    if (!context) throw CaptureError(CaptureErrorKind::kNoDevice, kNoBusAdvice);
    dc1394camera_list_t* list = nullptr;
    const dc1394error_t err = ops_.CameraEnumerate(context, &list);
    if (err != DC1394_SUCCESS) {
      ops_.Free(context);
      throw CaptureError(CaptureErrorKind::kNoDevice, "IEEE-1394: cannot list the cameras on the bus (" +
                                                          Dc1394ErrorText(err) +
                                                          "); check the cables and that the cameras are powered");
    }
    guids_.clear();
    for (std::uint32_t i = 0; list && i < list->num; ++i) guids_.push_back(list->ids[i].guid);
    if (list) ops_.CameraFreeList(list);
    context_ = context;
    return context_;
  }

  // The GUID for one side: `wanted` if given (it must be on the bus), else the first found
  // camera that is not `other`.
  std::uint64_t Pick(std::uint64_t wanted, std::uint64_t other, const char* side) {
    std::lock_guard lock(mutex_);
    std::string found;
    for (auto g : guids_) found += (found.empty() ? "" : ", ") + GuidText(g);
    if (wanted != 0) {
      for (auto g : guids_) {
        if (g == wanted) return g;
      }
      throw CaptureError(CaptureErrorKind::kNoDevice,
                         std::string("IEEE-1394: the ") + side + " camera " + GuidText(wanted) +
                             " is not on the bus (found: " + (found.empty() ? "none" : found) +
                             "); check its cable or fix the GUID in the rig settings");
    }
    for (auto g : guids_) {
      if (g != other) return g;
    }
    throw CaptureError(CaptureErrorKind::kNoDevice,
                       "IEEE-1394: found " + std::to_string(guids_.size()) + " camera(s)" +
                           (found.empty() ? "" : " (" + found + ")") +
                           ", a stereo rig needs 2; check the cables and the cameras' power");
  }

 private:
  Dc1394Ops& ops_;
  std::mutex mutex_;
  dc1394_t* context_ = nullptr;
  std::vector<std::uint64_t> guids_;
};

std::optional<dc1394framerate_t> RateFor(double fps) {
  static const std::pair<double, dc1394framerate_t> kRates[] = {
      {1.875, DC1394_FRAMERATE_1_875}, {3.75, DC1394_FRAMERATE_3_75}, {7.5, DC1394_FRAMERATE_7_5},
      {15, DC1394_FRAMERATE_15},       {30, DC1394_FRAMERATE_30},     {60, DC1394_FRAMERATE_60},
      {120, DC1394_FRAMERATE_120},     {240, DC1394_FRAMERATE_240}};
  for (const auto& [f, r] : kRates) {
    if (std::fabs(f - fps) < 1e-6) return r;
  }
  return std::nullopt;
}

class Dc1394Camera final : public CameraStream {
 public:
  Dc1394Camera(std::shared_ptr<Dc1394Bus> bus, const Dc1394Options& options, bool left,
               std::shared_ptr<std::atomic<std::uint64_t>> left_guid)
      : bus_(std::move(bus)), options_(options), left_(left), left_guid_(std::move(left_guid)) {}
  ~Dc1394Camera() override { Stop(); }

  void Start() override {
    if (camera_) return;
    Dc1394Ops& ops = bus_->ops();
    dc1394_t* context = bus_->Open();
    const std::uint64_t guid = left_ ? bus_->Pick(options_.left_guid, options_.right_guid, "left")
                                     : bus_->Pick(options_.right_guid, left_guid_->load(), "right");
    if (left_) left_guid_->store(guid);
    info_ = CameraInfo{};
    info_.device = "1394:" + GuidText(guid);
    info_.driver = "libdc1394";
    camera_ = ops.CameraNew(context, guid);
    if (!camera_) {
      throw CaptureError(CaptureErrorKind::kNoDevice, info_.device +
                                                          ": cannot open the camera (it may have been unplugged "
                                                          "or be in use by another program)");
    }
    try {
      Configure();
    } catch (...) {
      Stop();
      throw;
    }
  }

  void Stop() override {
    if (!camera_) return;
    Dc1394Ops& ops = bus_->ops();
    if (transmitting_) ops.VideoSetTransmission(camera_, DC1394_OFF);
    if (capturing_) ops.CaptureStop(camera_);
    transmitting_ = capturing_ = false;
    ops.CameraFree(camera_);
    camera_ = nullptr;
  }

  std::optional<CameraFrame> Dequeue(std::chrono::milliseconds timeout) override {
    if (!capturing_) {
      throw CaptureError(CaptureErrorKind::kDriverError, info_.device + ": Dequeue before Start");
    }
    Dc1394Ops& ops = bus_->ops();
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    dc1394video_frame_t* frame = nullptr;
    while (true) {
      const dc1394error_t err = ops.CaptureDequeue(camera_, DC1394_CAPTURE_POLICY_POLL, &frame);
      if (err != DC1394_SUCCESS) {
        throw CaptureError(CaptureErrorKind::kUnplugged,
                           info_.device + " (" + info_.name + "): capture failed (" + Dc1394ErrorText(err) +
                               "); the camera was unplugged or the bus was reset — reconnect "
                               "it and restart capture");
      }
      if (frame) break;
      if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    std::optional<CameraFrame> out;
    const int w = options_width_;
    const int h = options_height_;
    const std::size_t stride = frame->stride ? frame->stride : static_cast<std::size_t>(w) * 2;
    if (frame->size[0] == static_cast<std::uint32_t>(w) && frame->size[1] == static_cast<std::uint32_t>(h) &&
        frame->image && frame->image_bytes >= stride * (h - 1) + static_cast<std::size_t>(w) * 2) {
      CameraFrame f;
      f.image = Image(w, h, PixelFormat::kUyvy);
      for (int y = 0; y < h; ++y) {
        std::memcpy(f.image.row(y), frame->image + stride * y, f.image.stride);
      }
      f.timestamp_ns = static_cast<std::int64_t>(frame->timestamp) * 1000;
      if (last_timestamp_ns_) {
        const double gap = static_cast<double>(f.timestamp_ns - *last_timestamp_ns_) / period_ns_;
        const auto missing = static_cast<std::int64_t>(std::llround(gap)) - 1;
        if (missing > 0) {
          dropped_ += static_cast<std::uint64_t>(missing);
          sequence_ += static_cast<std::uint64_t>(missing);
        }
      }
      last_timestamp_ns_ = f.timestamp_ns;
      f.sequence = sequence_++;
      out = std::move(f);
    } else {
      ++dropped_;
    }
    const dc1394error_t err = ops.CaptureEnqueue(camera_, frame);
    if (err != DC1394_SUCCESS) {
      throw CaptureError(CaptureErrorKind::kDriverError,
                         info_.device + ": cannot return a DMA buffer (" + Dc1394ErrorText(err) + ")");
    }
    return out;
  }

  CameraInfo Info() const override { return info_; }
  std::uint64_t DroppedFrames() const override { return dropped_.load(); }

 private:
  [[noreturn]] void Fail(const std::string& what, dc1394error_t err,
                         CaptureErrorKind kind = CaptureErrorKind::kDriverError) {
    throw CaptureError(kind, info_.device + " (" + info_.name + "): " + what + " (" + Dc1394ErrorText(err) + ")");
  }

  void Configure() {
    Dc1394Ops& ops = bus_->ops();
    info_.name = std::string(camera_->vendor ? camera_->vendor : "") + " " + (camera_->model ? camera_->model : "");
    info_.bus = "unit " + std::to_string(camera_->unit);
    info_.width = options_width_;
    info_.height = options_height_;
    info_.format = PixelFormat::kUyvy;
    info_.native_format = "YUV422";
    info_.fps = options_.fps;

    dc1394video_modes_t modes{};
    if (auto err = ops.VideoGetSupportedModes(camera_, &modes); err != DC1394_SUCCESS) {
      Fail("cannot read the supported video modes", err);
    }
    bool has_mode = false;
    for (std::uint32_t i = 0; i < modes.num; ++i) {
      has_mode |= modes.modes[i] == DC1394_VIDEO_MODE_640x480_YUV422;
    }
    if (!has_mode) {
      throw CaptureError(CaptureErrorKind::kUnsupportedFormat,
                         info_.device + " (" + info_.name +
                             "): the camera does not offer 640x480 YUV422 (IIDC format 0 mode "
                             "3); facecap needs it");
    }
    const auto rate = RateFor(options_.fps);
    dc1394framerates_t rates{};
    if (auto err = ops.VideoGetSupportedFramerates(camera_, DC1394_VIDEO_MODE_640x480_YUV422, &rates);
        err != DC1394_SUCCESS) {
      Fail("cannot read the supported frame rates", err);
    }
    bool has_rate = false;
    for (std::uint32_t i = 0; i < rates.num; ++i) has_rate |= rates.framerates[i] == *rate;
    if (!has_rate) {
      throw CaptureError(CaptureErrorKind::kUnsupportedFormat,
                         info_.device + " (" + info_.name + "): 640x480 YUV422 at " + std::to_string(options_.fps) +
                             " fps is not offered by the camera; choose another IIDC rate");
    }
    if (options_.iso_speed_mbps > 400) {
      if (auto err = ops.VideoSetOperationMode(camera_, DC1394_OPERATION_MODE_1394B); err != DC1394_SUCCESS) {
        Fail("cannot switch to 1394b operation for 800 Mb/s (use iso_speed_mbps 400)", err);
      }
    }
    dc1394speed_t speed = DC1394_ISO_SPEED_400;
    switch (options_.iso_speed_mbps) {
      case 100:
        speed = DC1394_ISO_SPEED_100;
        break;
      case 200:
        speed = DC1394_ISO_SPEED_200;
        break;
      case 800:
        speed = DC1394_ISO_SPEED_800;
        break;
      default:
        break;
    }
    if (auto err = ops.VideoSetIsoSpeed(camera_, speed); err != DC1394_SUCCESS) {
      Fail("cannot set ISO speed " + std::to_string(options_.iso_speed_mbps) + " Mb/s", err);
    }
    if (auto err = ops.VideoSetMode(camera_, DC1394_VIDEO_MODE_640x480_YUV422); err != DC1394_SUCCESS) {
      Fail("cannot set 640x480 YUV422", err, CaptureErrorKind::kUnsupportedFormat);
    }
    if (auto err = ops.VideoSetFramerate(camera_, *rate); err != DC1394_SUCCESS) {
      Fail("cannot set " + std::to_string(options_.fps) + " fps", err, CaptureErrorKind::kUnsupportedFormat);
    }
    auto manual = [&](dc1394feature_t feature, const char* name) {
      if (auto err = ops.FeatureSetMode(camera_, feature, DC1394_FEATURE_MODE_MANUAL); err != DC1394_SUCCESS) {
        info_.warnings.push_back(std::string(name) + ": could not be set to manual (" + Dc1394ErrorText(err) +
                                 "); it stays automatic");
      }
    };
    if (options_.manual_exposure) manual(DC1394_FEATURE_EXPOSURE, "exposure");
    if (options_.manual_white_balance) manual(DC1394_FEATURE_WHITE_BALANCE, "white balance");

    if (auto err = ops.CaptureSetup(camera_, options_.dma_buffers, DC1394_CAPTURE_FLAGS_DEFAULT);
        err != DC1394_SUCCESS) {
      if (err == DC1394_NO_BANDWIDTH) {
        Fail(
            "not enough isochronous bandwidth on the bus for this camera; lower the frame "
            "rate, use 800 Mb/s, or put the cameras on separate 1394 cards",
            err, CaptureErrorKind::kUnsupportedFormat);
      }
      Fail("cannot set up DMA capture", err);
    }
    capturing_ = true;
    if (auto err = ops.VideoSetTransmission(camera_, DC1394_ON); err != DC1394_SUCCESS) {
      Fail("cannot start isochronous transmission", err);
    }
    transmitting_ = true;
    period_ns_ = 1e9 / options_.fps;
    last_timestamp_ns_.reset();
    sequence_ = 0;
  }

  std::shared_ptr<Dc1394Bus> bus_;
  Dc1394Options options_;
  bool left_;
  std::shared_ptr<std::atomic<std::uint64_t>> left_guid_;
  static constexpr int options_width_ = 640;
  static constexpr int options_height_ = 480;
  dc1394camera_t* camera_ = nullptr;
  bool capturing_ = false;
  bool transmitting_ = false;
  double period_ns_ = 1e9 / 30.0;
  std::optional<std::int64_t> last_timestamp_ns_;
  std::uint64_t sequence_ = 0;
  std::atomic<std::uint64_t> dropped_{0};
  CameraInfo info_;
};

}  // namespace

void Dc1394Options::Check() const {
  if (!RateFor(fps)) {
    throw InputError("Dc1394Options.fps: " + std::to_string(fps) +
                     " is not an IIDC rate (1.875, 3.75, 7.5, 15, 30, 60, 120, 240)");
  }
  if (iso_speed_mbps != 100 && iso_speed_mbps != 200 && iso_speed_mbps != 400 && iso_speed_mbps != 800) {
    throw InputError("Dc1394Options.iso_speed_mbps: must be 100, 200, 400 or 800");
  }
  if (dma_buffers < 2 || dma_buffers > 64) {
    throw InputError("Dc1394Options.dma_buffers: must be in [2, 64]");
  }
  if (left_guid != 0 && left_guid == right_guid) {
    throw InputError("Dc1394Options: left_guid and right_guid name the same camera");
  }
}

std::vector<Dc1394CameraId> EnumerateDc1394Cameras(Dc1394Ops& ops) {
  dc1394_t* context = ops.New();
  if (!context) throw CaptureError(CaptureErrorKind::kNoDevice, kNoBusAdvice);
  std::vector<Dc1394CameraId> out;
  dc1394camera_list_t* list = nullptr;
  if (ops.CameraEnumerate(context, &list) == DC1394_SUCCESS && list) {
    for (std::uint32_t i = 0; i < list->num; ++i) {
      Dc1394CameraId id;
      id.guid = list->ids[i].guid;
      id.unit = list->ids[i].unit;
      if (dc1394camera_t* cam = ops.CameraNew(context, id.guid)) {
        id.vendor = cam->vendor ? cam->vendor : "";
        id.model = cam->model ? cam->model : "";
        ops.CameraFree(cam);
      }
      out.push_back(std::move(id));
    }
    ops.CameraFreeList(list);
  }
  ops.Free(context);
  return out;
}

std::unique_ptr<StereoSource> MakeDc1394StereoSource(const Dc1394Options& options,
                                                     const PairedStereoSource::Options& pairing, Dc1394Ops& ops) {
  options.Check();
  auto bus = std::make_shared<Dc1394Bus>(ops);
  auto left_guid = std::make_shared<std::atomic<std::uint64_t>>(options.left_guid);
  PairedStereoSource::Options paired = pairing;
  paired.pairing.period_ns = static_cast<std::int64_t>(1e9 / options.fps);
  return std::make_unique<PairedStereoSource>(std::make_unique<Dc1394Camera>(bus, options, true, left_guid),
                                              std::make_unique<Dc1394Camera>(bus, options, false, left_guid), paired,
                                              "dc1394");
}

}  // namespace facecap
