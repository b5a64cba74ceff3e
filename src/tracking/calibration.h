// Stereo calibration on OpenCV (chessboard or symmetric circle grid): detect the pattern in each
// pair, refine the corners, calibrate each camera, then the pair (cv::stereoCalibrate with the
// intrinsics fixed), reject views whose reprojection error is far above the rest (and say which),
// and report the RMS reprojection error, the epipolar error and the baseline.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "tracking/stereo_rig.h"

namespace facecap {

enum class CalibrationPattern { kChessboard, kCircleGrid };

struct CalibrationOptions {
  CalibrationPattern pattern = CalibrationPattern::kChessboard;
  int columns = 9;  // inner corners (chessboard) or circles per row
  int rows = 6;
  double square_mm = 25.0;  // corner or circle spacing
  int min_pairs = 5;
  double reject_factor = 3.0;  // drop a view whose error exceeds factor × the median (and 1 px)
  void Validate() const;
};

struct CalibrationView {
  std::string left_name, right_name;
  bool found = false;     // pattern detected in both images
  bool used = false;      // kept for the final calibration
  double error_px = 0.0;  // RMS reprojection error of this pair
  std::string note;       // why it was not used
};

struct CalibrationSummary {
  int pairs_used = 0;
  double rms_px = 0.0;
  double epipolar_error_px = 0.0;
  double baseline_mm = 0.0;
  std::vector<CalibrationView> views;
  std::string BriefReport() const;
};

struct CalibrationImagePair {
  std::string left_name, right_name;
  std::filesystem::path left_path, right_path;
};

// Pairs of files from two globs (sorted; counts must match). Throws InputError otherwise.
std::vector<CalibrationImagePair> MatchCalibrationImages(const std::string& left_glob, const std::string& right_glob);

// Throws InputError when fewer than min_pairs usable pairs remain (naming the rejected views).
StereoRig CalibrateStereo(const std::vector<CalibrationImagePair>& pairs, const CalibrationOptions& options,
                          CalibrationSummary* summary);

}  // namespace facecap
