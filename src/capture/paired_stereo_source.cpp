#include "capture/internal/paired_stereo_source.h"

#include <sstream>

namespace facecap {

void PairedStereoSource::Options::Check() const {
  pairing.Check();
  if (max_ready == 0) throw InputError("PairedStereoSource::Options.max_ready: must be > 0");
  if (dequeue_timeout.count() <= 0) {
    throw InputError("PairedStereoSource::Options.dequeue_timeout: must be > 0");
  }
}

PairedStereoSource::PairedStereoSource(std::unique_ptr<CameraStream> left, std::unique_ptr<CameraStream> right,
                                       Options options, std::string kind)
    : options_(options), kind_(std::move(kind)), pairer_(options.pairing) {
  options_.Check();
  if (!left || !right) throw InputError("PairedStereoSource: both cameras are required");
  cameras_[0] = std::move(left);
  cameras_[1] = std::move(right);
}

PairedStereoSource::~PairedStereoSource() { Stop(); }

void PairedStereoSource::Start() {
  if (started_) return;
  cameras_[0]->Start();
  try {
    cameras_[1]->Start();
  } catch (...) {
    cameras_[0]->Stop();
    throw;
  }
  stop_ = false;
  {
    std::lock_guard lock(mutex_);
    error_.reset();
    // Pair on the rate the cameras settled on, which may differ from the one asked for.
    const double fps = cameras_[0]->Info().fps;
    if (fps > 0.0 && pairer_.stats().pairs == 0) {
      FramePairer::Options pairing = options_.pairing;
      pairing.period_ns = static_cast<std::int64_t>(1e9 / fps);
      pairer_ = FramePairer(pairing);
    }
  }
  started_ = true;
  threads_[0] = std::thread([this] { Run(CameraSide::kLeft); });
  threads_[1] = std::thread([this] { Run(CameraSide::kRight); });
}

void PairedStereoSource::Stop() {
  if (!started_) return;
  stop_ = true;
  for (auto& t : threads_) {
    if (t.joinable()) t.join();
  }
  cameras_[0]->Stop();
  cameras_[1]->Stop();
  started_ = false;
  ready_cv_.notify_all();
}

void PairedStereoSource::Run(CameraSide side) {
  CameraStream& camera = *cameras_[static_cast<int>(side)];
  while (!stop_) {
    try {
      std::optional<CameraFrame> frame = camera.Dequeue(options_.dequeue_timeout);
      if (!frame) continue;
      std::lock_guard lock(mutex_);
      pairer_.Push(side, std::move(*frame));
      bool any = false;
      while (auto pair = pairer_.Pop()) {
        if (ready_.size() >= options_.max_ready) {
          ready_.pop_front();
          ++overrun_;
        }
        ready_.push_back(std::move(*pair));
        any = true;
      }
      if (any) ready_cv_.notify_one();
    } catch (const CaptureError& e) {
      std::lock_guard lock(mutex_);
      if (!error_) error_ = e;
      stop_ = true;
      ready_cv_.notify_all();
    } catch (const std::exception& e) {
      std::lock_guard lock(mutex_);
      if (!error_) error_ = CaptureError(CaptureErrorKind::kDriverError, e.what());
      stop_ = true;
      ready_cv_.notify_all();
    }
  }
}

std::optional<StereoFrame> PairedStereoSource::Next(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  ready_cv_.wait_for(lock, timeout, [&] { return !ready_.empty() || error_ || !started_; });
  if (!ready_.empty()) {
    StereoFrame pair = std::move(ready_.front());
    ready_.pop_front();
    ++delivered_;
    return pair;
  }
  if (error_) throw *error_;
  return std::nullopt;
}

SourceInfo PairedStereoSource::Info() const {
  const CameraInfo l = cameras_[0]->Info();
  const CameraInfo r = cameras_[1]->Info();
  SourceInfo info;
  info.kind = kind_;
  info.cameras = {l.device, r.device};
  info.width = l.width;
  info.height = l.height;
  info.format = l.format;
  info.fps = l.fps;
  info.live = true;
  std::ostringstream d;
  d << kind_ << " " << l.device << " (" << l.name << ") + " << r.device << " (" << r.name << "), " << l.width << "x"
    << l.height << " " << l.native_format << " @ " << l.fps << " fps";
  info.description = d.str();
  for (const auto& w : l.warnings) info.warnings.push_back(l.device + ": " + w);
  for (const auto& w : r.warnings) info.warnings.push_back(r.device + ": " + w);
  return info;
}

SourceStats PairedStereoSource::Stats() const {
  std::lock_guard lock(mutex_);
  SourceStats s;
  const auto& p = pairer_.stats();
  s.frames = delivered_;
  s.dropped_left = cameras_[0]->DroppedFrames();
  s.dropped_right = cameras_[1]->DroppedFrames();
  s.unpaired_left = p.unpaired_left;
  s.unpaired_right = p.unpaired_right;
  s.overrun = overrun_;
  s.last_skew_ns = p.last_skew_ns;
  s.mean_abs_skew_ns = p.mean_abs_skew_ns;
  s.max_abs_skew_ns = p.max_abs_skew_ns;
  return s;
}

}  // namespace facecap
