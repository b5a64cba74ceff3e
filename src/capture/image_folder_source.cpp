#include "capture/image_folder_source.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>

#include "capture/internal/opencv_image.h"
#include "util/error.h"

namespace facecap {

std::vector<std::filesystem::path> ImageFolderSource::ListImages(const std::filesystem::path& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    throw InputError(dir.string() + ": not a folder (expected a folder of images, one per frame)");
  }
  static const char* kExt[] = {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm", ".ppm"};
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    if (!e.is_regular_file()) continue;
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    if (std::find(std::begin(kExt), std::end(kExt), ext) != std::end(kExt)) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

ImageFolderSource::ImageFolderSource(std::filesystem::path left_dir, std::filesystem::path right_dir, Options options)
    : left_dir_(std::move(left_dir)), right_dir_(std::move(right_dir)), options_(options) {
  if (!(options_.fps > 0.0)) throw InputError("ImageFolderSource::Options.fps: must be > 0");
  left_ = ListImages(left_dir_);
  right_ = ListImages(right_dir_);
  if (left_.empty()) throw InputError(left_dir_.string() + ": no images (png, jpg, bmp, tif, pgm, ppm)");
  if (right_.empty()) throw InputError(right_dir_.string() + ": no images (png, jpg, bmp, tif, pgm, ppm)");
  if (left_.size() != right_.size()) {
    throw InputError(left_dir_.string() + " holds " + std::to_string(left_.size()) + " images but " +
                     right_dir_.string() + " holds " + std::to_string(right_.size()) +
                     "; each folder needs one image per frame, paired by sorted file name");
  }
}

void ImageFolderSource::Start() { next_ = 0; }

std::optional<StereoFrame> ImageFolderSource::Next(std::chrono::milliseconds) {
  if (next_ >= left_.size()) {
    if (!options_.loop) return std::nullopt;
    next_ = 0;
  }
  StereoFrame frame = Read(next_++);
  const auto t = static_cast<std::int64_t>(std::llround(static_cast<double>(delivered_) * 1e9 / options_.fps));
  frame.left.timestamp_ns = frame.right.timestamp_ns = t;
  frame.sequence = delivered_++;
  stats_.frames = delivered_;
  return frame;
}

StereoFrame ImageFolderSource::Read(std::size_t k) {
  if (k >= left_.size()) {
    throw InputError("images: pair " + std::to_string(k) + " asked of " + std::to_string(left_.size()));
  }
  auto read = [&](const std::filesystem::path& file) {
    const cv::Mat mat = cv::imread(file.string(), cv::IMREAD_COLOR);
    if (mat.empty())
      throw InputError(file.string() + ": cannot read the image (missing, or not an image OpenCV reads)");
    if (width_ == 0) {
      width_ = mat.cols;
      height_ = mat.rows;
    } else if (mat.cols != width_ || mat.rows != height_) {
      throw InputError(file.string() + ": image is " + std::to_string(mat.cols) + "x" + std::to_string(mat.rows) +
                       ", the sequence started at " + std::to_string(width_) + "x" + std::to_string(height_));
    }
    return ImageFromMat(mat);
  };
  StereoFrame frame;
  frame.left.image = read(left_[k]);
  frame.right.image = read(right_[k]);
  frame.left.timestamp_ns = frame.right.timestamp_ns =
      static_cast<std::int64_t>(std::llround(static_cast<double>(k) * 1e9 / options_.fps));
  frame.left.sequence = frame.right.sequence = k;
  frame.sequence = k;
  return frame;
}

SourceInfo ImageFolderSource::Info() const {
  SourceInfo info;
  info.kind = "images";
  info.cameras = {left_dir_.string(), right_dir_.string()};
  info.width = width_;
  info.height = height_;
  info.format = PixelFormat::kBgr;
  info.fps = options_.fps;
  info.frame_count = static_cast<std::int64_t>(left_.size());
  info.description =
      "images " + left_dir_.string() + " + " + right_dir_.string() + " (" + std::to_string(left_.size()) + " pairs)";
  return info;
}

}  // namespace facecap
