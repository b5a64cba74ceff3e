// Two folders of still images (left/, right/) as a stereo source: files sorted by name, the
// k-th file of each folder form pair k, read with OpenCV imread as BGR. Timestamps are
// synthesised from the frame rate (k / fps, both cameras equal); per-camera sequence = k.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "capture/stereo_source.h"

namespace facecap {

class ImageFolderSource final : public StereoSource {
 public:
  struct Options {
    double fps = 30.0;  // for the synthesised timestamps
    bool loop = false;  // start over after the last pair
  };

  // Lists both folders now; throws InputError naming the folder when one is missing, holds no
  // images, or the counts differ.
  ImageFolderSource(std::filesystem::path left_dir, std::filesystem::path right_dir, Options options);
  ImageFolderSource(std::filesystem::path left_dir, std::filesystem::path right_dir)
      : ImageFolderSource(std::move(left_dir), std::move(right_dir), Options{}) {}

  void Start() override;
  void Stop() override {}
  // Throws InputError naming the file when an image cannot be read or its size differs.
  std::optional<StereoFrame> Next(std::chrono::milliseconds timeout) override;
  bool AtEnd() const override { return !options_.loop && next_ >= left_.size(); }
  SourceInfo Info() const override;
  SourceStats Stats() const override { return stats_; }

  // Random access: pair k (0 ≤ k < size()), stamped k / fps. Throws InputError naming the file
  // when an image cannot be read or its size differs from the first one read.
  StereoFrame Read(std::size_t k);
  std::size_t size() const { return left_.size(); }

  // Image files of a folder (png, jpg, jpeg, bmp, tif, tiff, pgm, ppm), sorted by name.
  static std::vector<std::filesystem::path> ListImages(const std::filesystem::path& dir);

 private:
  std::filesystem::path left_dir_;
  std::filesystem::path right_dir_;
  Options options_;
  std::vector<std::filesystem::path> left_;
  std::vector<std::filesystem::path> right_;
  std::size_t next_ = 0;
  std::uint64_t delivered_ = 0;
  int width_ = 0;
  int height_ = 0;
  SourceStats stats_;
};

}  // namespace facecap
