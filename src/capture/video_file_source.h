// Two video files (left, right) as a stereo source through OpenCV VideoCapture: the k-th frame
// of each file form pair k, as BGR. Timestamps are the files' own presentation times
// (CAP_PROP_POS_MSEC) where the container has them, else k / fps.
//
// Two recordings started at different moments: with `right_offset_ms` = D (the right video's
// first frame came D ms after the left's, on the left's clock), the right's timestamps are
// shifted by D and the earlier video's first round(|D| · fps / 1000) frames are skipped, so that
// pair k holds the frames nearest in time; what is left of D (under half a frame) stays in the
// timestamps, for the tracker to triangulate at one instant (TrackerOptions::align_views).
#pragma once

#include <filesystem>
#include <memory>
#include <utility>

#include "capture/stereo_source.h"

namespace cv {
class VideoCapture;
}

namespace facecap {

class VideoFileSource final : public StereoSource {
 public:
  // Files are opened by Start(); throws InputError naming the file when it cannot be opened.
  VideoFileSource(std::filesystem::path left_file, std::filesystem::path right_file, double right_offset_ms = 0.0);
  ~VideoFileSource() override;

  void Start() override;
  void Stop() override;
  // Ends (AtEnd) when either file ends; a length mismatch is reported through TakeNotices().
  std::optional<StereoFrame> Next(std::chrono::milliseconds timeout) override;
  bool AtEnd() const override { return at_end_; }
  SourceInfo Info() const override;
  SourceStats Stats() const override { return stats_; }
  std::vector<std::string> TakeNotices() override { return std::exchange(notices_, {}); }

  // Random access (after Start()): the next Next() delivers pair k, counted from the first pair
  // (the offset's skipped frames excluded). False when a video's backend cannot seek there.
  bool SeekPair(std::int64_t k);

 private:
  std::filesystem::path files_[2];
  std::unique_ptr<cv::VideoCapture> captures_[2];
  double fps_ = 0.0;
  int width_ = 0;
  int height_ = 0;
  std::int64_t frame_count_ = -1;
  bool at_end_ = false;
  std::uint64_t delivered_ = 0;
  std::int64_t last_ns_[2] = {0, 0};
  double right_offset_ms_ = 0.0;
  std::int64_t read_[2] = {0, 0};     // frames decoded from each file (the skipped ones too)
  std::int64_t skipped_[2] = {0, 0};  // each file's first frames the offset leaves unpaired
  SourceStats stats_;
  std::vector<std::string> notices_;
};

}  // namespace facecap
