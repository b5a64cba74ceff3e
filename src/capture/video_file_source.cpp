#include "capture/video_file_source.h"

#include <cmath>
#include <opencv2/videoio.hpp>
#include <utility>

#include "capture/opencv_image.h"
#include "util/error.h"

namespace facecap {

VideoFileSource::VideoFileSource(std::filesystem::path left_file, std::filesystem::path right_file)
    : files_{std::move(left_file), std::move(right_file)} {}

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
      throw InputError(files_[k].string() +
                       ": cannot open the video (not a format this OpenCV build decodes)");
    }
  }
  fps_ = captures_[0]->get(cv::CAP_PROP_FPS);
  if (!(fps_ > 0.0) || !std::isfinite(fps_)) fps_ = 30.0;
  width_ = static_cast<int>(captures_[0]->get(cv::CAP_PROP_FRAME_WIDTH));
  height_ = static_cast<int>(captures_[0]->get(cv::CAP_PROP_FRAME_HEIGHT));
  const auto n0 = static_cast<std::int64_t>(captures_[0]->get(cv::CAP_PROP_FRAME_COUNT));
  const auto n1 = static_cast<std::int64_t>(captures_[1]->get(cv::CAP_PROP_FRAME_COUNT));
  frame_count_ = (n0 > 0 && n1 > 0) ? std::min(n0, n1) : -1;
  at_end_ = false;
  delivered_ = 0;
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
    auto t_ns = static_cast<std::int64_t>(std::llround(
        std::isfinite(pos_ms) ? pos_ms * 1e6 : -1.0));
    if (delivered_ > 0 && t_ns <= last_ns_[k]) {
      t_ns = static_cast<std::int64_t>(std::llround(static_cast<double>(delivered_) * 1e9 / fps_));
      if (t_ns <= last_ns_[k]) t_ns = last_ns_[k] + 1;
    }
    if (delivered_ == 0 && t_ns < 0) t_ns = 0;
    last_ns_[k] = t_ns;
    cams[k]->timestamp_ns = t_ns;
    cams[k]->sequence = delivered_;
  }
  if (!got[0] || !got[1]) {
    at_end_ = true;
    if (got[0] != got[1]) {
      notices_.push_back(files_[got[0] ? 1 : 0].string() + " ended after " +
                         std::to_string(delivered_) + " frames, before " +
                         files_[got[0] ? 0 : 1].string() + "; the rest of the longer video is ignored");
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
