#include "capture/video_file_source.h"

#include <cmath>
#include <limits>
#include <opencv2/videoio.hpp>
#include <utility>

#include "capture/internal/opencv_image.h"
#include "util/error.h"

namespace facecap {

VideoFileSource::VideoFileSource(std::filesystem::path left_file, std::filesystem::path right_file,
                                 double right_offset_ms)
    : files_{std::move(left_file), std::move(right_file)}, right_offset_ms_(right_offset_ms) {
  if (!std::isfinite(right_offset_ms_)) throw InputError("videos: the offset between the videos is not finite");
}

VideoFileSource::~VideoFileSource() { Stop(); }

void VideoFileSource::Start() {
  Stop();
  for (int k = 0; k < 2; ++k) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(files_[k], ec)) {
      throw InputError(files_[k].string() + ": no such video file");
    }
    captures_[k] = std::make_unique<cv::VideoCapture>(files_[k].string());
    if (!captures_[k]->isOpened()) {
      throw InputError(files_[k].string() + ": cannot open the video (not a format this OpenCV build decodes)");
    }
  }
  fps_ = captures_[0]->get(cv::CAP_PROP_FPS);
  if (!(fps_ > 0.0) || !std::isfinite(fps_)) fps_ = 30.0;
  width_ = static_cast<int>(captures_[0]->get(cv::CAP_PROP_FRAME_WIDTH));
  height_ = static_cast<int>(captures_[0]->get(cv::CAP_PROP_FRAME_HEIGHT));
  // The earlier video's first frames have no partner in the later one.
  const auto skip = static_cast<std::int64_t>(std::llround(std::abs(right_offset_ms_) * 1e-3 * fps_));
  const int earlier = right_offset_ms_ > 0.0 ? 0 : 1;
  read_[0] = read_[1] = 0;
  for (std::int64_t i = 0; i < skip; ++i) {
    if (!captures_[earlier]->grab()) {
      throw InputError(files_[earlier].string() + ": ended within the " + std::to_string(skip) +
                       " frames the offset between the videos skips");
    }
    ++read_[earlier];
  }
  skipped_[0] = read_[0];
  skipped_[1] = read_[1];
  const auto n0 = static_cast<std::int64_t>(captures_[0]->get(cv::CAP_PROP_FRAME_COUNT)) - read_[0];
  const auto n1 = static_cast<std::int64_t>(captures_[1]->get(cv::CAP_PROP_FRAME_COUNT)) - read_[1];
  frame_count_ = (n0 > 0 && n1 > 0) ? std::min(n0, n1) : -1;
  at_end_ = false;
  delivered_ = 0;
}

bool VideoFileSource::SeekPair(std::int64_t k) {
  if (!captures_[0] || k < 0) return false;
  for (int v = 0; v < 2; ++v) {
    const std::int64_t target = k + skipped_[v];
    if (!captures_[v]->set(cv::CAP_PROP_POS_FRAMES, static_cast<double>(target))) return false;
    read_[v] = target;
    last_ns_[v] = std::numeric_limits<std::int64_t>::min();  // times may go back after a seek
  }
  at_end_ = false;
  return true;
}

void VideoFileSource::Stop() {
  for (auto& c : captures_) c.reset();
}

std::optional<StereoFrame> VideoFileSource::Next(std::chrono::milliseconds) {
  if (at_end_ || !captures_[0]) return std::nullopt;
  StereoFrame frame;
  CameraFrame* cams[2] = {&frame.left, &frame.right};
  bool got[2] = {false, false};
  for (int k = 0; k < 2; ++k) {
    cv::Mat mat;
    got[k] = captures_[k]->read(mat) && !mat.empty();
    if (!got[k]) continue;
    cams[k]->image = ImageFromMat(mat);
    // After read(), POS_MSEC is the decoded frame's presentation time for most backends; some
    // report the next frame's or nothing, so a time that does not advance falls back to k / fps.
    const double pos_ms = captures_[k]->get(cv::CAP_PROP_POS_MSEC);
    const std::int64_t shift_ns = k == 1 ? std::llround(right_offset_ms_ * 1e6) : 0;
    auto t_ns = std::isfinite(pos_ms) && pos_ms >= 0.0 ? std::llround(pos_ms * 1e6) + shift_ns : -1;
    const std::int64_t index = read_[k]++;
    if ((delivered_ > 0 && t_ns <= last_ns_[k]) || t_ns < 0) {
      t_ns = std::llround(static_cast<double>(index) * 1e9 / fps_) + shift_ns;
      if (delivered_ > 0 && t_ns <= last_ns_[k]) t_ns = last_ns_[k] + 1;
    }
    last_ns_[k] = t_ns;
    cams[k]->timestamp_ns = t_ns;
    cams[k]->sequence = delivered_;
  }
  if (!got[0] || !got[1]) {
    at_end_ = true;
    if (got[0] != got[1]) {
      notices_.push_back(files_[got[0] ? 1 : 0].string() + " ended after " + std::to_string(delivered_) +
                         " frames, before " + files_[got[0] ? 0 : 1].string() +
                         "; the rest of the longer video is ignored");
    }
    return std::nullopt;
  }
  frame.sequence = delivered_++;
  stats_.frames = delivered_;
  return frame;
}

SourceInfo VideoFileSource::Info() const {
  SourceInfo info;
  info.kind = "videos";
  info.cameras = {files_[0].string(), files_[1].string()};
  info.width = width_;
  info.height = height_;
  info.format = PixelFormat::kBgr;
  info.fps = fps_;
  info.frame_count = frame_count_;
  info.description = "videos " + files_[0].string() + " + " + files_[1].string();
  return info;
}

}  // namespace facecap
