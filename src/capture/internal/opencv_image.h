// Copies between OpenCV matrices and capture Images (internal to the file sources).
#pragma once

#include <opencv2/core.hpp>

#include "capture/frame.h"

namespace facecap {

// A BGR (CV_8UC3) or grey (CV_8UC1) matrix as an Image; other types are converted to BGR.
Image ImageFromMat(const cv::Mat& mat);

}  // namespace facecap
