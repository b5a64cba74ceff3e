#include "tracking/calibration.h"

#include <glob.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "util/error.h"

namespace facecap {
namespace {

std::vector<std::string> Glob(const std::string& pattern) {
  glob_t g{};
  std::vector<std::string> out;
  if (::glob(pattern.c_str(), 0, nullptr, &g) == 0) {
    for (size_t i = 0; i < g.gl_pathc; ++i) out.emplace_back(g.gl_pathv[i]);
  }
  globfree(&g);
  std::sort(out.begin(), out.end());
  return out;
}

bool Detect(const cv::Mat& grey, const CalibrationOptions& o, std::vector<cv::Point2f>* points) {
  const cv::Size size(o.columns, o.rows);
  if (o.pattern == CalibrationPattern::kChessboard) {
    if (!cv::findChessboardCorners(grey, size, *points, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
      return false;
    }
    cv::cornerSubPix(grey, *points, cv::Size(5, 5), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 50, 1e-4));
    return true;
  }
  return cv::findCirclesGrid(grey, size, *points, cv::CALIB_CB_SYMMETRIC_GRID);
}

double ViewError(const std::vector<cv::Point3f>& board, const std::vector<cv::Point2f>& seen, const cv::Mat& k,
                 const cv::Mat& d, const cv::Mat& rvec, const cv::Mat& tvec) {
  std::vector<cv::Point2f> projected;
  cv::projectPoints(board, rvec, tvec, k, d, projected);
  double sum = 0.0;
  for (size_t i = 0; i < seen.size(); ++i) {
    const cv::Point2f e = projected[i] - seen[i];
    sum += e.x * e.x + e.y * e.y;
  }
  return std::sqrt(sum / static_cast<double>(seen.size()));
}

}  // namespace

void CalibrationOptions::Validate() const {
  if (columns < 2 || rows < 2) throw InputError("calibration: the board needs at least 2x2 points");
  if (!(square_mm > 0.0)) throw InputError("calibration: square size must be > 0 mm");
  if (min_pairs < 3) throw InputError("calibration: min_pairs must be >= 3");
  if (!(reject_factor > 1.0)) throw InputError("calibration: reject_factor must be > 1");
}

std::string CalibrationSummary::BriefReport() const {
  std::ostringstream s;
  s << pairs_used << " pairs used, RMS " << rms_px << " px, epipolar " << epipolar_error_px << " px, baseline "
    << baseline_mm << " mm";
  for (const CalibrationView& v : views) {
    if (!v.used) s << "\n  rejected " << v.left_name << " / " << v.right_name << ": " << v.note;
  }
  return s.str();
}

std::vector<CalibrationImagePair> MatchCalibrationImages(const std::string& left_glob, const std::string& right_glob) {
  const std::vector<std::string> l = Glob(left_glob), r = Glob(right_glob);
  if (l.empty()) throw InputError("calibrate: no files match --left " + left_glob);
  if (r.empty()) throw InputError("calibrate: no files match --right " + right_glob);
  if (l.size() != r.size()) {
    throw InputError("calibrate: " + std::to_string(l.size()) + " left images but " + std::to_string(r.size()) +
                     " right images; give matching pairs");
  }
  std::vector<CalibrationImagePair> out;
  for (size_t i = 0; i < l.size(); ++i) {
    out.push_back(
        {std::filesystem::path(l[i]).filename().string(), std::filesystem::path(r[i]).filename().string(), l[i], r[i]});
  }
  return out;
}

namespace {

// The board's points (mm) in its own plane, row by row.
std::vector<cv::Point3f> BoardPoints(const CalibrationOptions& options) {
  std::vector<cv::Point3f> board;
  for (int r = 0; r < options.rows; ++r) {
    for (int c = 0; c < options.columns; ++c) {
      board.emplace_back(static_cast<float>(c * options.square_mm), static_cast<float>(r * options.square_mm), 0.0f);
    }
  }
  return board;
}

// One pair's images (empty when unreadable) and their sharpness.
struct LoadedPair {
  cv::Mat left, right;
  double left_sharpness = 0.0, right_sharpness = 0.0;
};

// The variance of the image's Laplacian.
double Sharpness(const cv::Mat& grey) {
  cv::Mat lap;
  cv::Laplacian(grey, lap, CV_64F);
  cv::Scalar mean, sd;
  cv::meanStdDev(lap, mean, sd);
  return sd[0] * sd[0];
}

// Every pair read, and what the set's images share.
struct PairImages {
  std::vector<LoadedPair> loaded;
  cv::Size left_size, right_size;  // the size most pairs have
  int most = 0;                    // the pairs of that size
  double median_sharpness = 0.0;
};

// Every pair read first: the set's image size is the one most pairs have (an odd image at the
// head of the list must not decide it), and a blurred image is named against the set's median
// sharpness (the variance of its Laplacian).
PairImages ReadPairs(const std::vector<CalibrationImagePair>& pairs) {
  PairImages images;
  images.loaded.resize(pairs.size());
  std::map<std::pair<std::pair<int, int>, std::pair<int, int>>, int> size_count;
  std::vector<double> all_sharpness;
  for (size_t i = 0; i < pairs.size(); ++i) {
    LoadedPair& d = images.loaded[i];
    d.left = cv::imread(pairs[i].left_path.string(), cv::IMREAD_GRAYSCALE);
    d.right = cv::imread(pairs[i].right_path.string(), cv::IMREAD_GRAYSCALE);
    if (d.left.empty() || d.right.empty()) continue;
    ++size_count[{{d.left.cols, d.left.rows}, {d.right.cols, d.right.rows}}];
    d.left_sharpness = Sharpness(d.left);
    d.right_sharpness = Sharpness(d.right);
    all_sharpness.push_back(d.left_sharpness);
    all_sharpness.push_back(d.right_sharpness);
  }
  for (const auto& [sizes, count] : size_count) {
    if (count > images.most) {
      images.most = count;
      images.left_size = cv::Size(sizes.first.first, sizes.first.second);
      images.right_size = cv::Size(sizes.second.first, sizes.second.second);
    }
  }
  if (!all_sharpness.empty()) {
    std::nth_element(all_sharpness.begin(), all_sharpness.begin() + all_sharpness.size() / 2, all_sharpness.end());
    images.median_sharpness = all_sharpness[all_sharpness.size() / 2];
  }
  return images;
}

// The pairs whose pattern both images show: their corners, and each one's view in the summary.
struct StereoCorners {
  std::vector<std::vector<cv::Point2f>> left, right;
  std::vector<size_t> view_of;
};

std::string SizeText(const cv::Size& z) { return std::to_string(z.width) + "x" + std::to_string(z.height); }

// The pattern detected in every pair of the set's size; a view in the summary for each pair,
// with why it is not used (unreadable, another size, no pattern, blurred). Frees the pixels of
// the pairs it uses.
StereoCorners DetectPatterns(const std::vector<CalibrationImagePair>& pairs, const CalibrationOptions& options,
                             PairImages* images, CalibrationSummary* s) {
  StereoCorners corners;
  const cv::Size& left_size = images->left_size;
  const cv::Size& right_size = images->right_size;
  const double median_sharpness = images->median_sharpness;
  for (size_t i = 0; i < pairs.size(); ++i) {
    const CalibrationImagePair& p = pairs[i];
    LoadedPair& d = images->loaded[i];
    CalibrationView v;
    v.left_name = p.left_name;
    v.right_name = p.right_name;
    const cv::Mat& l = d.left;
    const cv::Mat& r = d.right;
    if (l.empty() || r.empty()) {
      v.note = std::string("cannot read the ") + (l.empty() ? "left" : "right") + " image";
      s->views.push_back(v);
      continue;
    }
    if (l.size() != left_size || r.size() != right_size) {
      v.note = "image size " + SizeText(l.size()) + " / " + SizeText(r.size()) + " differs from the set's " +
               SizeText(left_size) + " / " + SizeText(right_size) + " (" + std::to_string(images->most) + " of " +
               std::to_string(pairs.size()) + " pairs)";
      s->views.push_back(v);
      continue;
    }
    std::vector<cv::Point2f> lp, rp;
    const bool left_found = Detect(l, options, &lp);
    const bool right_found = left_found && Detect(r, options, &rp);
    if (!left_found || !right_found) {
      const bool left_side = !left_found;
      const double sharp = left_side ? d.left_sharpness : d.right_sharpness;
      v.note = std::string("pattern not found in the ") + (left_side ? "left" : "right") + " image";
      if (median_sharpness > 0.0 && sharp < 0.3 * median_sharpness) {
        std::ostringstream m;
        m.precision(2);
        m << " (blurred: sharpness " << sharp / median_sharpness << " of the set's median)";
        v.note += m.str();
      }
      s->views.push_back(v);
      continue;
    }
    d = LoadedPair{};  // the pixels are no longer needed
    v.found = true;
    corners.left.push_back(lp);
    corners.right.push_back(rp);
    corners.view_of.push_back(s->views.size());
    s->views.push_back(v);
  }
  return corners;
}

// InputError saying why, with the number of pairs and the views without the pattern.
[[noreturn]] void FailCalibration(const std::string& why, const StereoCorners& corners,
                                  const CalibrationOptions& options, const CalibrationSummary& s) {
  std::ostringstream m;
  m << "calibrate: " << why << " (" << corners.left.size() << " pairs with the pattern, need " << options.min_pairs
    << ")";
  for (const CalibrationView& v : s.views) {
    if (!v.found) m << "\n  " << v.left_name << " / " << v.right_name << ": " << v.note;
  }
  throw InputError(m.str());
}

// Each camera's intrinsics and distortion.
struct CameraFits {
  cv::Mat k1, d1, k2, d2;
};

// Each camera calibrated on its own, the views far above the median error dropped (noted in
// the summary) and the cameras calibrated again; InputError when too few pairs remain.
CameraFits CalibrateCameras(const std::vector<cv::Point3f>& board, const PairImages& images,
                            const CalibrationOptions& options, StereoCorners* corners, CalibrationSummary* s) {
  CameraFits fits;
  std::vector<std::vector<cv::Point2f>>& left_pts = corners->left;
  std::vector<std::vector<cv::Point2f>>& right_pts = corners->right;
  std::vector<size_t>& view_of = corners->view_of;
  for (int round = 0; round < 2; ++round) {
    std::vector<std::vector<cv::Point3f>> objects(left_pts.size(), board);
    std::vector<cv::Mat> rv1, tv1, rv2, tv2;
    fits.k1 = cv::Mat();
    fits.k2 = cv::Mat();
    cv::calibrateCamera(objects, left_pts, images.left_size, fits.k1, fits.d1, rv1, tv1);
    cv::calibrateCamera(objects, right_pts, images.right_size, fits.k2, fits.d2, rv2, tv2);
    // Per-view errors; reject outliers once, then recalibrate.
    std::vector<double> errors(left_pts.size());
    for (size_t i = 0; i < left_pts.size(); ++i) {
      errors[i] = std::max(ViewError(board, left_pts[i], fits.k1, fits.d1, rv1[i], tv1[i]),
                           ViewError(board, right_pts[i], fits.k2, fits.d2, rv2[i], tv2[i]));
      s->views[view_of[i]].error_px = errors[i];
    }
    if (round == 1) break;
    std::vector<double> sorted = errors;
    std::sort(sorted.begin(), sorted.end());
    const double limit = std::max(1.0, options.reject_factor * sorted[sorted.size() / 2]);
    std::vector<std::vector<cv::Point2f>> kl, kr;
    std::vector<size_t> kv;
    for (size_t i = 0; i < errors.size(); ++i) {
      if (errors[i] <= limit) {
        kl.push_back(left_pts[i]);
        kr.push_back(right_pts[i]);
        kv.push_back(view_of[i]);
      } else {
        std::ostringstream note;
        note << "reprojection error " << errors[i] << " px, over " << limit << " px";
        s->views[view_of[i]].note = note.str();
      }
    }
    if (kl.size() == left_pts.size()) break;
    left_pts = kl;
    right_pts = kr;
    view_of = kv;
    if (static_cast<int>(left_pts.size()) < options.min_pairs) {
      FailCalibration("too few pairs after rejecting outliers", *corners, options, *s);
    }
  }
  return fits;
}

// The pair calibrated with each camera's intrinsics fixed (its RMS error into the summary, the
// views it used marked), as a rig.
StereoRig CalibratePair(const std::vector<cv::Point3f>& board, const PairImages& images, const StereoCorners& corners,
                        CameraFits* fits, CalibrationSummary* s) {
  const cv::Size& left_size = images.left_size;
  const cv::Size& right_size = images.right_size;
  cv::Mat& k1 = fits->k1;
  cv::Mat& d1 = fits->d1;
  cv::Mat& k2 = fits->k2;
  cv::Mat& d2 = fits->d2;
  cv::Mat r, t, e, f;
  std::vector<std::vector<cv::Point3f>> objects(corners.left.size(), board);
  s->rms_px = cv::stereoCalibrate(objects, corners.left, corners.right, k1, d1, k2, d2, left_size, r, t, e, f,
                                  cv::CALIB_FIX_INTRINSIC,
                                  cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-7));
  for (size_t i : corners.view_of) s->views[i].used = true;
  s->pairs_used = static_cast<int>(corners.left.size());

  StereoRig rig;
  cv::cv2eigen(k1, rig.left.k);
  cv::cv2eigen(k2, rig.right.k);
  for (int i = 0; i < 5; ++i) {
    rig.left.distortion[i] = i < d1.cols * d1.rows ? d1.at<double>(i) : 0.0;
    rig.right.distortion[i] = i < d2.cols * d2.rows ? d2.at<double>(i) : 0.0;
  }
  rig.left.width = left_size.width;
  rig.left.height = left_size.height;
  rig.right.width = right_size.width;
  rig.right.height = right_size.height;
  cv::cv2eigen(r, rig.r);
  cv::cv2eigen(t, rig.t);
  rig.Validate();
  return rig;
}

// Epipolar error over the used views: distance of each right corner from its epipolar line
// (pixels converted to facecap's convention, centre at +0.5).
double MeanEpipolarError(const StereoRig& rig, const StereoCorners& corners) {
  const std::vector<std::vector<cv::Point2f>>& left_pts = corners.left;
  const std::vector<std::vector<cv::Point2f>>& right_pts = corners.right;
  double sum = 0.0;
  int count = 0;
  for (size_t i = 0; i < left_pts.size(); ++i) {
    for (size_t k = 0; k < left_pts[i].size(); ++k) {
      sum += rig.EpipolarDistance({left_pts[i][k].x + 0.5, left_pts[i][k].y + 0.5},
                                  {right_pts[i][k].x + 0.5, right_pts[i][k].y + 0.5});
      ++count;
    }
  }
  return count ? sum / count : 0.0;
}

}  // namespace

StereoRig CalibrateStereo(const std::vector<CalibrationImagePair>& pairs, const CalibrationOptions& options,
                          CalibrationSummary* summary) {
  options.Validate();
  CalibrationSummary local;
  CalibrationSummary& s = summary ? *summary : local;
  s = CalibrationSummary{};
  const std::vector<cv::Point3f> board = BoardPoints(options);
  PairImages images = ReadPairs(pairs);
  StereoCorners corners = DetectPatterns(pairs, options, &images, &s);
  if (static_cast<int>(corners.left.size()) < options.min_pairs) {
    FailCalibration("too few usable pairs", corners, options, s);
  }
  CameraFits fits = CalibrateCameras(board, images, options, &corners, &s);
  StereoRig rig = CalibratePair(board, images, corners, &fits, &s);
  s.epipolar_error_px = MeanEpipolarError(rig, corners);
  s.baseline_mm = rig.baseline_mm();
  return rig;
}

}  // namespace facecap
