#include "tracking/marker_calibration.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <sstream>
#include <unsupported/Eigen/NonLinearOptimization>
#include <unsupported/Eigen/NumericalDiff>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "tracking/assignment.h"
#include "tracking/triangulation.h"
#include "util/error.h"
#include "util/stats.h"

namespace facecap {
namespace {

constexpr double kNominalBaseline = 100.0;  // mm: the rig is triangulated at this scale, then scaled

struct Match {
  int frame = 0;
  Eigen::Vector2d left_px, right_px;  // facecap's pixel convention
  Eigen::Vector3d left_n, right_n;    // undistorted normalised image points (x, y, 1)
};

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

// The Sampson distance of a match under E = [t]× R, in normalised image units: the first-order
// distance of the pair from the surface x_rᵀ E x_l = 0.
double Sampson(const Eigen::Matrix3d& e, const Match& m) {
  const Eigen::Vector3d el = e * m.left_n, er = e.transpose() * m.right_n;
  const double denom = el.x() * el.x() + el.y() * el.y() + er.x() * er.x() + er.y() * er.y();
  return denom > 0.0 ? m.right_n.dot(el) / std::sqrt(denom) : 0.0;
}

// Levenberg–Marquardt on the Sampson distances over the pose's five degrees of freedom: a
// rotation increment (3) and the baseline direction moved in its tangent plane (2).
struct SampsonFunctor {
  using Scalar = double;
  enum { InputsAtCompileTime = Eigen::Dynamic, ValuesAtCompileTime = Eigen::Dynamic };
  using InputType = Eigen::VectorXd;
  using ValueType = Eigen::VectorXd;
  using JacobianType = Eigen::MatrixXd;

  const std::vector<const Match*>* matches = nullptr;
  Eigen::Matrix3d r0;
  Eigen::Vector3d t0, b1, b2;
  double focal = 1.0;  // the distances in pixels

  void Pose(const Eigen::VectorXd& x, Eigen::Matrix3d* r, Eigen::Vector3d* t) const {
    const Eigen::Vector3d w = x.head<3>();
    const double angle = w.norm();
    *r = (angle > 0.0 ? Eigen::AngleAxisd(angle, w / angle).toRotationMatrix() : Eigen::Matrix3d::Identity()) * r0;
    *t = (t0 + x[3] * b1 + x[4] * b2).normalized();
  }
  int inputs() const { return 5; }
  int values() const { return static_cast<int>(matches->size()); }
  int operator()(const Eigen::VectorXd& x, Eigen::VectorXd& f) const {
    Eigen::Matrix3d r;
    Eigen::Vector3d t;
    Pose(x, &r, &t);
    const Eigen::Matrix3d e = Skew(t) * r;
    for (size_t i = 0; i < matches->size(); ++i) f[static_cast<Eigen::Index>(i)] = focal * Sampson(e, *(*matches)[i]);
    return 0;
  }
};

void RefinePose(const std::vector<const Match*>& matches, double focal, Eigen::Matrix3d* r, Eigen::Vector3d* t) {
  if (matches.size() < 5) return;
  for (int round = 0; round < 2; ++round) {  // re-centred once: the increments stay small
    SampsonFunctor f;
    f.matches = &matches;
    f.r0 = *r;
    f.t0 = t->normalized();
    f.b1 = f.t0.unitOrthogonal();
    f.b2 = f.t0.cross(f.b1);
    f.focal = focal;
    Eigen::NumericalDiff<SampsonFunctor, Eigen::Central> diff(f);
    Eigen::LevenbergMarquardt<Eigen::NumericalDiff<SampsonFunctor, Eigen::Central>> lm(diff);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(5);
    lm.minimize(x);
    f.Pose(x, r, t);
  }
}

// The template's layout fitted to one frame's triangulated stickers (a similarity, by
// assignment and Umeyama in turn): per point its template marker or −1. Empty when the fit
// does not take.
std::vector<int> LabelStickers(const std::vector<Eigen::Vector3d>& points, const Eigen::Matrix3Xd& layout) {
  const int n = static_cast<int>(points.size()), m = static_cast<int>(layout.cols());
  if (n < 4 || m < 4) return {};
  Eigen::Matrix3Xd p(3, n);
  for (int i = 0; i < n; ++i) p.col(i) = points[static_cast<size_t>(i)];
  const Eigen::Vector3d cp = p.rowwise().mean(), cl = layout.rowwise().mean();
  const double rl = std::sqrt((layout.colwise() - cl).squaredNorm() / m);
  const double rp = std::sqrt((p.colwise() - cp).squaredNorm() / n);
  Eigen::Matrix4d fit = Eigen::Matrix4d::Identity();  // layout_from_points
  fit.topLeftCorner<3, 3>() *= rl / rp;
  fit.topRightCorner<3, 1>() = cl - (rl / rp) * cp;
  std::vector<int> label;
  for (int iteration = 0; iteration < 10; ++iteration) {
    Eigen::Matrix3Xd q = (fit.topLeftCorner<3, 3>() * p).colwise() + fit.topRightCorner<3, 1>();
    Eigen::MatrixXd cost(n, m);
    for (int i = 0; i < n; ++i) {
      for (int k = 0; k < m; ++k) cost(i, k) = (q.col(i) - layout.col(k)).norm();
    }
    label = SolveAssignment(cost, 0.4 * rl);
    std::vector<int> from, to;
    for (int i = 0; i < n; ++i) {
      if (label[static_cast<size_t>(i)] >= 0) from.push_back(i), to.push_back(label[static_cast<size_t>(i)]);
    }
    if (from.size() < 4) return {};
    Eigen::Matrix3Xd a(3, static_cast<Eigen::Index>(from.size())), b(3, a.cols());
    for (size_t k = 0; k < from.size(); ++k) {
      a.col(static_cast<Eigen::Index>(k)) = p.col(from[k]);
      b.col(static_cast<Eigen::Index>(k)) = layout.col(to[k]);
    }
    fit = Eigen::umeyama(a, b, true);
  }
  // Accepted when most of the template is found and it fits within a face's difference from the
  // default head's proportions.
  const Eigen::Matrix3Xd q = (fit.topLeftCorner<3, 3>() * p).colwise() + fit.topRightCorner<3, 1>();
  int found = 0;
  double sq = 0.0;
  for (int i = 0; i < n; ++i) {
    const int k = label[static_cast<size_t>(i)];
    if (k >= 0) ++found, sq += (q.col(i) - layout.col(k)).squaredNorm();
  }
  if (found < std::max(4, (3 * m) / 4) || std::sqrt(sq / found) > 0.12 * rl) return {};
  return label;
}

StereoRig WithPose(const CameraIntrinsics& left, const CameraIntrinsics& right, const Eigen::Matrix3d& r,
                   const Eigen::Vector3d& t_unit, double baseline) {
  StereoRig rig;
  rig.left = left;
  rig.right = right;
  rig.r = r;
  rig.t = t_unit.normalized() * baseline;
  return rig;
}

}  // namespace

void MarkerCalibrationOptions::Validate() const {
  if (!(match_tolerance_px > 0.0) || !(ransac_threshold_px > 0.0) || !(epipolar_gate_px > 0.0)) {
    throw InputError("calibration from the stickers: the matching tolerances must be > 0 px");
  }
  if (!(max_homography_fraction > 0.0 && max_homography_fraction <= 1.0)) {
    throw InputError("calibration from the stickers: max_homography_fraction must lie in (0, 1]");
  }
  if (max_correspondences < 50 || min_correspondences < 8 || min_blobs < 5) {
    throw InputError(
        "calibration from the stickers: too few matches allowed (at least 50 pooled, 8 needed, "
        "5 blobs a frame)");
  }
  const bool by_baseline = baseline_mm > 0.0;
  const bool by_stickers = sticker_distance_mm > 0.0 || !sticker_a.empty() || !sticker_b.empty();
  if (by_baseline == by_stickers) {
    throw InputError(
        "calibration from the stickers: give the scale either as the baseline (mm between the two "
        "cameras' lenses) or as the measured distance between two named stickers, not both");
  }
  if (by_stickers &&
      (sticker_a.empty() || sticker_b.empty() || sticker_a == sticker_b || !(sticker_distance_mm > 0.0))) {
    throw InputError(
        "calibration from the stickers: a sticker distance needs two different sticker names and a "
        "distance > 0 mm (e.g. left_outer_eye,right_outer_eye,95)");
  }
  if (!std::isfinite(baseline_mm) || !std::isfinite(sticker_distance_mm)) {
    throw InputError("calibration from the stickers: the scale must be a finite number of mm");
  }
}

std::string MarkerCalibrationSummary::BriefReport() const {
  std::ostringstream s;
  s.precision(3);
  s << "calibration from the stickers: " << correspondences << " matches in " << frames_matched << " of " << frames
    << " frames (" << inliers << " within the RANSAC distance); epipolar error RMS " << epipolar_rms_px
    << " px, median " << epipolar_median_px << " px; baseline " << baseline_mm << " mm (" << scale_from
    << "); one homography explains " << 100.0 * homography_fraction << " % of the matches (" << labelled_frames
    << " frames' stickers named)";
  return s.str();
}

std::vector<int> MatchBlobsByShift(const std::vector<Eigen::Vector2d>& left, const std::vector<Eigen::Vector2d>& right,
                                   double tolerance_px) {
  std::vector<int> out(left.size(), -1);
  if (left.empty() || right.empty()) return out;
  // The shift that carries most left blobs onto right ones: each pair's difference is a
  // candidate, scored by the truncated distance of every left blob to its nearest right blob.
  auto nearest = [&](const Eigen::Vector2d& p) {
    double best = std::numeric_limits<double>::infinity();
    for (const Eigen::Vector2d& q : right) best = std::min(best, (q - p).squaredNorm());
    return std::sqrt(best);
  };
  double best_cost = std::numeric_limits<double>::infinity();
  Eigen::Vector2d shift = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& l : left) {
    for (const Eigen::Vector2d& r : right) {
      const Eigen::Vector2d s = r - l;
      double cost = 0.0;
      for (const Eigen::Vector2d& p : left) {
        cost += std::min(nearest(p + s), tolerance_px);
        if (cost >= best_cost) break;
      }
      if (cost < best_cost) best_cost = cost, shift = s;
    }
  }
  // The mean shift of the blobs it carries within the tolerance, then one-to-one matches.
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  int count = 0;
  for (const Eigen::Vector2d& p : left) {
    for (const Eigen::Vector2d& q : right) {
      if ((q - p - shift).norm() < tolerance_px) sum += q - p, ++count;
    }
  }
  if (count > 0) shift = sum / count;
  Eigen::MatrixXd cost(static_cast<Eigen::Index>(left.size()), static_cast<Eigen::Index>(right.size()));
  for (size_t i = 0; i < left.size(); ++i) {
    for (size_t j = 0; j < right.size(); ++j) {
      cost(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = (right[j] - left[i] - shift).norm();
    }
  }
  return SolveAssignment(cost, tolerance_px);
}

namespace {

// What the steps of CalibrateRigFromMarkers share: the take, the cameras, the template and the
// options.
struct StickerInput {
  const std::vector<StereoBlobs>& frames;
  const CameraIntrinsics& left;
  const CameraIntrinsics& right;
  const MarkerTemplate& templ;
  const MarkerCalibrationOptions& options;
  double focal;  // px: the mean of the cameras' focal lengths, for distances in pixels
};

// The pose between the cameras as it is found and refined: the rotation and the baseline's
// direction.
struct RigPose {
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::UnitX();
};

Match MakeMatch(const StickerInput& in, int f, const Eigen::Vector2d& l, const Eigen::Vector2d& r) {
  Match m;
  m.frame = f;
  m.left_px = l;
  m.right_px = r;
  m.left_n = in.left.Normalise(l).homogeneous();
  m.right_n = in.right.Normalise(r).homogeneous();
  return m;
}

// At most `max_count` of the matches, evenly spread over them.
std::vector<const Match*> Subsample(const std::vector<const Match*>& all, int max_count) {
  if (static_cast<int>(all.size()) <= max_count) return all;
  std::vector<const Match*> out;
  out.reserve(static_cast<size_t>(max_count));
  const double step = static_cast<double>(all.size()) / max_count;
  for (int k = 0; k < max_count; ++k) out.push_back(all[static_cast<size_t>(k * step)]);
  return out;
}

// The matches of `set` whose Sampson distance under the pose is within `gate_px`.
std::vector<const Match*> InliersOf(const StickerInput& in, const RigPose& pose, const std::vector<const Match*>& set,
                                    double gate_px) {
  const Eigen::Matrix3d e = Skew(pose.t.normalized()) * pose.r;
  std::vector<const Match*> out;
  for (const Match* m : set) {
    if (std::abs(in.focal * Sampson(e, *m)) < gate_px) out.push_back(m);
  }
  return out;
}

// The first matching's pooled matches, and each matched frame's mean shift.
struct ShiftMatches {
  std::vector<Match> matches;
  std::vector<std::optional<Eigen::Vector2d>> frame_shift;
};

// Step 1: the matches by each frame's common shift; InputError when too few.
ShiftMatches MatchFramesByShift(const StickerInput& in, MarkerCalibrationSummary* s) {
  const std::vector<StereoBlobs>& frames = in.frames;
  const MarkerCalibrationOptions& options = in.options;
  ShiftMatches out;
  out.frame_shift.resize(frames.size());
  for (size_t f = 0; f < frames.size(); ++f) {
    const StereoBlobs& b = frames[f];
    if (static_cast<int>(b.left.size()) < options.min_blobs || static_cast<int>(b.right.size()) < options.min_blobs) {
      continue;
    }
    // A view with many more blobs than stickers shows blue things besides the face: its shift
    // would be a vote among them (and the vote costs the fourth power of the blobs).
    if (b.left.size() > 3 * static_cast<size_t>(in.templ.size()) ||
        b.right.size() > 3 * static_cast<size_t>(in.templ.size())) {
      ++s->cluttered_frames;
      continue;
    }
    const std::vector<int> j = MatchBlobsByShift(b.left, b.right, options.match_tolerance_px);
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    int n = 0;
    for (size_t i = 0; i < j.size(); ++i) {
      if (j[i] < 0) continue;
      out.matches.push_back(MakeMatch(in, static_cast<int>(f), b.left[i], b.right[static_cast<size_t>(j[i])]));
      sum += b.right[static_cast<size_t>(j[i])] - b.left[i], ++n;
    }
    if (n > 0) out.frame_shift[f] = sum / n;
  }
  if (static_cast<int>(out.matches.size()) < options.min_correspondences) {
    throw InputError("calibration from the stickers: only " + std::to_string(out.matches.size()) +
                     " sticker matches between the views in " + std::to_string(frames.size()) + " frames (at least " +
                     std::to_string(options.min_correspondences) +
                     " needed): record a take in which both cameras see the stickers (the colour predicate may "
                     "not fit them: brush it first)" +
                     (s->cluttered_frames > 0
                          ? "; " + std::to_string(s->cluttered_frames) +
                                " frames showed more than three blobs a sticker (blue things in view?)"
                          : std::string()));
  }
  return out;
}

// A take that one homography explains — a flat picture, a head that neither turns nor moves
// towards the cameras, cameras that only rotate — leaves the pose ambiguous (an essential
// matrix fits it as well, and a wrong one fits it too). Records the fraction it explains;
// InputError when that is over the options' maximum.
void RejectFlatTake(const StickerInput& in, const std::vector<cv::Point2d>& pl, const std::vector<cv::Point2d>& pr,
                    MarkerCalibrationSummary* s) {
  const MarkerCalibrationOptions& options = in.options;
  cv::Mat h_mask;
  const cv::Mat h = cv::findHomography(pl, pr, cv::RANSAC, options.ransac_threshold_px / in.focal, h_mask, 2000, 0.999);
  s->homography_fraction = h.empty() ? 0.0 : cv::countNonZero(h_mask) / static_cast<double>(pl.size());
  if (s->homography_fraction > options.max_homography_fraction) {
    throw InputError("calibration from the stickers: one homography explains " +
                     std::to_string(static_cast<int>(std::lround(100.0 * s->homography_fraction))) +
                     " % of the sticker matches, so the take is too flat or still to fix the cameras' pose: "
                     "record a take in which the performer turns and nods the head and leans towards the cameras");
  }
}

// Each essential matrix of the RANSAC's best sample (the five-point solver gives up to ten)
// with the one of its four poses that puts the stickers in front of both cameras, refined
// (step 3's first half); the cameras of a rig that sees one face look the same way within
// kMaxRigTurnDeg, which rules out the twisted pair and poses that fit the matches by folding
// the face; of the rest, the one with the least median Sampson distance.
RigPose ChoosePose(const StickerInput& in, const std::vector<const Match*>& pooled, const std::vector<cv::Point2d>& pl,
                   const std::vector<cv::Point2d>& pr, const cv::Mat& e_cv, const cv::Mat& mask) {
  constexpr double kMaxRigTurnDeg = 60.0;
  const MarkerCalibrationOptions& options = in.options;
  const double focal = in.focal;
  RigPose pose;
  double best_cost = std::numeric_limits<double>::infinity();
  RigPose best = pose;
  auto consider = [&]() {
    if (Eigen::AngleAxisd(pose.r).angle() > kMaxRigTurnDeg * std::numbers::pi / 180.0) return;
    RefinePose(InliersOf(in, pose, pooled, options.ransac_threshold_px), focal, &pose.r, &pose.t);
    RefinePose(InliersOf(in, pose, pooled, options.ransac_threshold_px), focal, &pose.r, &pose.t);
    std::vector<double> d;
    d.reserve(pooled.size());
    const Eigen::Matrix3d e = Skew(pose.t.normalized()) * pose.r;
    for (const Match* m : pooled) d.push_back(std::abs(focal * Sampson(e, *m)));
    const double cost = Quantile(d, 0.5);
    if (cost < best_cost && Eigen::AngleAxisd(pose.r).angle() <= kMaxRigTurnDeg * std::numbers::pi / 180.0) {
      best_cost = cost, best = pose;
    }
  };
  for (int k = 0; k + 3 <= e_cv.rows; k += 3) {
    cv::Mat r_cv, t_cv, in_front = mask.clone();
    if (cv::recoverPose(e_cv.rowRange(k, k + 3), pl, pr, r_cv, t_cv, 1.0, cv::Point2d(0, 0), in_front) <
        cv::countNonZero(mask) / 2) {
      continue;
    }
    cv::cv2eigen(r_cv, pose.r);
    cv::cv2eigen(t_cv, pose.t);
    consider();
  }
  // And a start that knows how rigs are built: the cameras parallel, side by side along the
  // image shift between the views. The face spans a few degrees of the view, so the matches
  // barely tell the baseline's depth component and the turn about the axis normal to the
  // baseline and the view; the RANSAC's pose can take a wrong value of both that fits within a
  // tenth of a pixel, and this start lies in the right valley.
  {
    Eigen::Vector2d shift = Eigen::Vector2d::Zero();
    for (const Match* m : pooled) shift += (m->right_n - m->left_n).head<2>();
    pose.r = Eigen::Matrix3d::Identity();
    pose.t = Eigen::Vector3d(shift.x(), shift.y(), 0.0).normalized();
    RefinePose(pooled, focal, &pose.r, &pose.t);  // all matches: nothing is an inlier of the start yet
    consider();
  }
  if (!std::isfinite(best_cost)) {
    throw InputError(
        "calibration from the stickers: no pose between the cameras fits the matches with both cameras "
        "facing the stickers; record a take with head motion (turn and nod the head) in front of both "
        "cameras");
  }
  return best;
}

// Step 2 (the pose from the pooled matches); InputError when no essential matrix fits them or the
// take is too flat.
RigPose EstimatePose(const StickerInput& in, const std::vector<const Match*>& pooled, MarkerCalibrationSummary* s) {
  std::vector<cv::Point2d> pl, pr;
  for (const Match* m : pooled) {
    pl.emplace_back(m->left_n.x(), m->left_n.y());
    pr.emplace_back(m->right_n.x(), m->right_n.y());
  }
  cv::Mat mask;
  const cv::Mat e_cv = cv::findEssentialMat(pl, pr, 1.0, cv::Point2d(0, 0), cv::RANSAC, 0.9999,
                                            in.options.ransac_threshold_px / in.focal, mask);
  if (e_cv.rows < 3) {
    throw InputError(
        "calibration from the stickers: no essential matrix fits the matches; record a take with head "
        "motion (turn and nod the head) in front of both cameras");
  }
  RejectFlatTake(in, pl, pr, s);
  return ChoosePose(in, pooled, pl, pr, e_cv, mask);
}

// Step 3's second matching: each frame of the first matching matched again inside the pose's
// epipolar band.
std::vector<Match> MatchInEpipolarBand(const StickerInput& in, const RigPose& pose,
                                       const std::vector<std::optional<Eigen::Vector2d>>& frame_shift) {
  const MarkerCalibrationOptions& options = in.options;
  std::vector<Match> second;
  const StereoRig rig = WithPose(in.left, in.right, pose.r, pose.t, kNominalBaseline);
  for (size_t f = 0; f < in.frames.size(); ++f) {
    if (!frame_shift[f]) continue;  // skipped or unmatched in the first pass
    const StereoBlobs& b = in.frames[f];
    const Eigen::Vector2d shift = *frame_shift[f];
    // Inside the band the shift still decides between stickers on one epipolar line (with
    // the cameras one above the other: the midline's stickers).
    Eigen::MatrixXd cost(static_cast<Eigen::Index>(b.left.size()), static_cast<Eigen::Index>(b.right.size()));
    for (size_t i = 0; i < b.left.size(); ++i) {
      for (size_t j = 0; j < b.right.size(); ++j) {
        const double epi = rig.EpipolarDistance(b.left[i], b.right[j]);
        const double off = (b.right[j] - b.left[i] - shift).norm();
        cost(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) =
            epi < options.epipolar_gate_px && off < 2.0 * options.match_tolerance_px ? off + epi : 1e9;
      }
    }
    const std::vector<int> j = SolveAssignment(cost);
    for (size_t i = 0; i < j.size(); ++i) {
      if (j[i] >= 0) {
        second.push_back(MakeMatch(in, static_cast<int>(f), b.left[i], b.right[static_cast<size_t>(j[i])]));
      }
    }
  }
  return second;
}

// Step 3's refinement on the second matching's inliers; InputError when too few matches lie in
// the band.
void RefineOnBandMatches(const StickerInput& in, const std::vector<Match>& second, RigPose* pose) {
  std::vector<const Match*> final_all;
  final_all.reserve(second.size());
  for (const Match& m : second) final_all.push_back(&m);
  if (static_cast<int>(final_all.size()) < in.options.min_correspondences) {
    throw InputError("calibration from the stickers: only " + std::to_string(final_all.size()) +
                     " matches lie near their epipolar lines; record a take with head motion (turn and nod the "
                     "head) in which both cameras see the stickers");
  }
  RefinePose(InliersOf(in, *pose, Subsample(final_all, in.options.max_correspondences), in.options.epipolar_gate_px),
             in.focal, &pose->r, &pose->t);
}

// A match and the template marker its sticker was named as.
struct NamedMatch {
  int marker = -1;
  const Match* match = nullptr;
};

// Step 4: each frame's stickers named by the template's layout (per labelled frame, its named
// matches).
std::vector<std::vector<NamedMatch>> NameStickers(const StickerInput& in, const RigPose& pose,
                                                  const std::vector<Match>& second) {
  const MarkerTemplate& templ = in.templ;
  Eigen::Matrix3Xd layout(3, templ.size());
  for (int k = 0; k < templ.size(); ++k) layout.col(k) = templ.markers[static_cast<size_t>(k)].layout;
  std::vector<std::vector<NamedMatch>> named;  // per labelled frame
  const StereoRig rig = WithPose(in.left, in.right, pose.r, pose.t, kNominalBaseline);
  std::vector<std::vector<const Match*>> by_frame(in.frames.size());
  for (const Match& m : second) by_frame[static_cast<size_t>(m.frame)].push_back(&m);
  for (const std::vector<const Match*>& frame : by_frame) {
    std::vector<Eigen::Vector3d> points;
    std::vector<const Match*> kept;
    for (const Match* m : frame) {
      const TriangulatedPoint p = Triangulate(rig, m->left_px, m->right_px, false);
      if (p.valid) points.push_back(p.point_in_world), kept.push_back(m);
    }
    const std::vector<int> label = LabelStickers(points, layout);
    if (label.empty()) continue;
    std::vector<NamedMatch> n;
    for (size_t i = 0; i < label.size(); ++i) {
      if (label[i] >= 0) n.push_back({label[i], kept[i]});
    }
    named.push_back(std::move(n));
  }
  return named;
}

// Step 5: the baseline (mm), typed or from the named stickers' measured distance; records what
// set it.
double ScaleBaseline(const StickerInput& in, const RigPose& pose, const std::vector<std::vector<NamedMatch>>& named,
                     MarkerCalibrationSummary* s) {
  const MarkerCalibrationOptions& options = in.options;
  const MarkerTemplate& templ = in.templ;
  const StereoRig rig = WithPose(in.left, in.right, pose.r, pose.t, kNominalBaseline);
  double baseline = options.baseline_mm;
  if (baseline > 0.0) {
    s->scale_from = "the typed baseline";
  } else {
    const int a = templ.Index(options.sticker_a), b = templ.Index(options.sticker_b);
    if (a < 0 || b < 0) {
      std::string names;
      for (const TemplateMarker& m : templ.markers) names += (names.empty() ? "" : ", ") + m.name;
      throw InputError("calibration from the stickers: the template has no sticker named '" +
                       (a < 0 ? options.sticker_a : options.sticker_b) + "' (it has: " + names + ")");
    }
    std::vector<double> distances;
    for (const std::vector<NamedMatch>& frame : named) {
      const Match* ma = nullptr;
      const Match* mb = nullptr;
      for (const NamedMatch& n : frame) {
        if (n.marker == a) ma = n.match;
        if (n.marker == b) mb = n.match;
      }
      if (ma == nullptr || mb == nullptr) continue;
      const TriangulatedPoint pa = Triangulate(rig, ma->left_px, ma->right_px, false);
      const TriangulatedPoint pb = Triangulate(rig, mb->left_px, mb->right_px, false);
      if (pa.valid && pb.valid) distances.push_back((pa.point_in_world - pb.point_in_world).norm());
    }
    if (distances.size() < 10) {
      throw InputError("calibration from the stickers: the stickers '" + options.sticker_a + "' and '" +
                       options.sticker_b + "' were told apart in only " + std::to_string(distances.size()) +
                       " frames (at least 10 needed): are all the template's stickers on the face and in view?");
    }
    s->scale_frames = static_cast<int>(distances.size());
    baseline = kNominalBaseline * options.sticker_distance_mm / Quantile(distances, 0.5);
    std::ostringstream from;
    from << options.sticker_a << " to " << options.sticker_b << " measured " << options.sticker_distance_mm
         << " mm, seen in " << distances.size() << " frames";
    s->scale_from = from.str();
  }
  return baseline;
}

// Step 6: the summary's counts and epipolar error over the final matches.
void SummariseFit(const StickerInput& in, const StereoRig& rig, const std::vector<Match>& second,
                  MarkerCalibrationSummary* s) {
  std::vector<double> epi;
  std::vector<bool> frame_seen(in.frames.size(), false);
  const Eigen::Matrix3d e = rig.Essential();
  for (const Match& m : second) {
    epi.push_back(rig.EpipolarDistance(m.left_px, m.right_px));
    frame_seen[static_cast<size_t>(m.frame)] = true;
    if (std::abs(in.focal * Sampson(e, m)) < in.options.ransac_threshold_px) ++s->inliers;
  }
  double sq = 0.0;
  for (double d : epi) sq += d * d;
  s->correspondences = static_cast<int>(second.size());
  s->frames_matched = static_cast<int>(std::count(frame_seen.begin(), frame_seen.end(), true));
  s->epipolar_rms_px = std::sqrt(sq / static_cast<double>(epi.size()));
  s->epipolar_median_px = Quantile(epi, 0.5);
}

}  // namespace

StereoRig CalibrateRigFromMarkers(const std::vector<StereoBlobs>& frames, const CameraIntrinsics& left,
                                  const CameraIntrinsics& right, const MarkerTemplate& templ,
                                  const MarkerCalibrationOptions& options, MarkerCalibrationSummary* summary) {
  options.Validate();
  MarkerCalibrationSummary s;
  s.frames = static_cast<int>(frames.size());
  const double focal = 0.25 * (left.k(0, 0) + left.k(1, 1) + right.k(0, 0) + right.k(1, 1));
  const StickerInput in{frames, left, right, templ, options, focal};

  // 1. Matches by each frame's common shift, pooled; the shift is kept for the second matching.
  const ShiftMatches first = MatchFramesByShift(in, &s);
  std::vector<const Match*> all;
  for (const Match& m : first.matches) all.push_back(&m);
  const std::vector<const Match*> pooled = Subsample(all, options.max_correspondences);

  // 2. The essential matrix by RANSAC on normalised points, and the pose it holds.
  RigPose pose = EstimatePose(in, pooled, &s);

  // 3. Refined (above) on the RANSAC's inliers, then on all matches of a second matching inside
  // the epipolar band (the first one's shift may take a wrong neighbour where stickers crowd).
  const std::vector<Match> second = MatchInEpipolarBand(in, pose, first.frame_shift);
  RefineOnBandMatches(in, second, &pose);

  // 4. Each frame's stickers named by the template's layout.
  const std::vector<std::vector<NamedMatch>> named = NameStickers(in, pose, second);
  s.labelled_frames = static_cast<int>(named.size());

  // 5. The scale.
  const double baseline = ScaleBaseline(in, pose, named, &s);
  StereoRig rig = WithPose(left, right, pose.r, pose.t, baseline);
  rig.Validate();

  // 6. What it achieved: the epipolar error of the final matches.
  SummariseFit(in, rig, second, &s);
  s.baseline_mm = baseline;
  if (summary != nullptr) *summary = s;
  return rig;
}

}  // namespace facecap
