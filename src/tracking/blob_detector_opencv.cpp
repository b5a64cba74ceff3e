// The OpenCV formulation of blob detection: the benchmark baseline (bench/) and a cross-check.
#include <opencv2/imgproc.hpp>

#include "tracking/blob_detector.h"

namespace facecap {

std::vector<Blob> DetectBlobsOpenCv(const Image& image, const ColourPredicate& predicate,
                                    const BlobDetectorOptions& options) {
  // Convert to a 3-channel YUV image (OpenCV has no direct YUYV → YUV 4:4:4 path: go via BGR).
  cv::Mat bgr;
  if (image.format == PixelFormat::kYuyv || image.format == PixelFormat::kUyvy) {
    const cv::Mat packed(image.height, image.width, CV_8UC2, const_cast<std::uint8_t*>(image.data.data()),
                         static_cast<size_t>(image.stride));
    cv::cvtColor(packed, bgr, image.format == PixelFormat::kYuyv ? cv::COLOR_YUV2BGR_YUYV : cv::COLOR_YUV2BGR_UYVY);
  } else if (image.format == PixelFormat::kBgr) {
    bgr = cv::Mat(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.data.data()),
                  static_cast<size_t>(image.stride));
  } else {
    const cv::Mat grey(image.height, image.width, CV_8UC1, const_cast<std::uint8_t*>(image.data.data()),
                       static_cast<size_t>(image.stride));
    cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
  }
  cv::Mat ycrcb;
  cv::cvtColor(bgr, ycrcb, cv::COLOR_BGR2YCrCb);
  // The predicate as inRange on luma and a per-pixel table look-up on (Cb, Cr).
  cv::Mat luma_ok;
  cv::inRange(ycrcb, cv::Scalar(predicate.y_min(), 0, 0), cv::Scalar(predicate.y_max(), 255, 255), luma_ok);
  cv::Mat mask(image.height, image.width, CV_8UC1);
  for (int y = 0; y < ycrcb.rows; ++y) {
    const cv::Vec3b* p = ycrcb.ptr<cv::Vec3b>(y);
    const std::uint8_t* ok = luma_ok.ptr<std::uint8_t>(y);
    std::uint8_t* m = mask.ptr<std::uint8_t>(y);
    for (int x = 0; x < ycrcb.cols; ++x) {
      m[x] = ok[x] && predicate.Test(p[x][0], p[x][2], p[x][1]) ? 255 : 0;
    }
  }
  if (options.median) cv::medianBlur(mask, mask, 3);
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  std::vector<Blob> out;
  for (int i = 1; i < n; ++i) {
    Blob b;
    b.area = stats.at<int>(i, cv::CC_STAT_AREA);
    if (b.area < options.min_area || b.area > options.max_area) continue;
    b.x = centroids.at<double>(i, 0) + 0.5;
    b.y = centroids.at<double>(i, 1) + 0.5;
    b.bbox = {stats.at<int>(i, cv::CC_STAT_LEFT), stats.at<int>(i, cv::CC_STAT_TOP),
              stats.at<int>(i, cv::CC_STAT_LEFT) + stats.at<int>(i, cv::CC_STAT_WIDTH),
              stats.at<int>(i, cv::CC_STAT_TOP) + stats.at<int>(i, cv::CC_STAT_HEIGHT)};
    b.weight = b.area;
    out.push_back(b);
  }
  return out;
}

}  // namespace facecap
