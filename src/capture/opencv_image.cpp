#include "capture/internal/opencv_image.h"

#include <cstring>
#include <opencv2/imgproc.hpp>

namespace facecap {

Image ImageFromMat(const cv::Mat& mat) {
  cv::Mat src = mat;
  if (src.depth() != CV_8U) src.convertTo(src, CV_8U);
  if (src.channels() == 4) cv::cvtColor(src, src, cv::COLOR_BGRA2BGR);
  const PixelFormat format = src.channels() == 1 ? PixelFormat::kGrey : PixelFormat::kBgr;
  Image out(src.cols, src.rows, format);
  for (int y = 0; y < src.rows; ++y) std::memcpy(out.row(y), src.ptr(y), out.stride);
  return out;
}

}  // namespace facecap
