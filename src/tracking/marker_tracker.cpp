#include "tracking/marker_tracker.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <sstream>

#include "capture/yuv.h"
#include "tracking/assignment.h"
#include "tracking/head_frame.h"
#include "tracking/triangulation.h"
#include "util/error.h"
#include "util/stats.h"

namespace facecap {
namespace {

constexpr double kForbidden = 1e9;

PixelRect Around(const Eigen::Vector2d& p, double radius) {
  return {static_cast<int>(std::floor(p.x() - radius)), static_cast<int>(std::floor(p.y() - radius)),
          static_cast<int>(std::ceil(p.x() + radius)) + 1, static_cast<int>(std::ceil(p.y() + radius)) + 1};
}

// When each view saw a marker, relative to the left camera's stamp (TrackStep aligns the views by it).
struct ViewTiming {
  double skew_s = 0.0;            // the right's stamp after the left's
  double step_s[2] = {0.0, 0.0};  // each view's time since its previous frame
  double readout_s = 0.0;         // rolling shutter: the time a frame's rows take to read out
  bool align = false;             // bring the views to the left's instant
  double heights[2] = {1.0, 1.0};
  // How long after the left's stamp view v saw a marker at image row y.
  double Delay(int v, double y) const {
    return (v == 1 ? skew_s : 0.0) + readout_s * std::clamp(y / heights[v], 0.0, 1.0);
  }
};

// Each view brought to the left's instant (its stamp) by its velocity since its previous frame:
// the right by the stamps' difference, and with a rolling shutter both by their rows' delay.
ViewTiming TimingAtLeft(const StereoFrame& frame, const std::int64_t (&last_stamp_ns)[2],
                        const TrackerOptions& options) {
  ViewTiming t;
  t.skew_s = 1e-9 * static_cast<double>(frame.right.timestamp_ns - frame.left.timestamp_ns);
  t.step_s[0] = 1e-9 * static_cast<double>(frame.left.timestamp_ns - last_stamp_ns[0]);
  t.step_s[1] = 1e-9 * static_cast<double>(frame.right.timestamp_ns - last_stamp_ns[1]);
  t.readout_s = 1e-3 * options.readout_ms;
  t.align = options.align_views && (t.skew_s != 0.0 || t.readout_s > 0.0) && t.step_s[0] > 0.0 && t.step_s[1] > 0.0;
  t.heights[0] = static_cast<double>(std::max(1, frame.left.image.height));
  t.heights[1] = static_cast<double>(std::max(1, frame.right.image.height));
  return t;
}

}  // namespace

void TrackerOptions::Validate() const {
  blobs.Validate();
  if (!(search_radius_px > 0 && max_search_radius_px >= search_radius_px && lost_radius_growth_px >= 0)) {
    throw InputError("tracker: search radii must be > 0 and max >= initial");
  }
  if (!(readout_ms >= 0.0 && readout_ms <= 1000.0)) throw InputError("tracker: readout_ms must lie in [0, 1000]");
  if (!(partial_area_fraction >= 0.0 && partial_area_fraction < 1.0)) {
    throw InputError("tracker: partial_area_fraction must lie in [0, 1)");
  }
  if (!(rescue_contrast >= 0.0 && rescue_angle_deg > 0.0 && rescue_angle_deg <= 180.0)) {
    throw InputError("tracker: rescue_contrast must be >= 0 (0: off) and rescue_angle_deg in (0, 180]");
  }
  if (!(max_epipolar_px > 0 && max_reprojection_px > 0 && max_neutral_deviation_mm > 0)) {
    throw InputError("tracker: thresholds must be > 0");
  }
  if (!(max_excursion_mm >= max_neutral_deviation_mm && max_face_speed_mm_s >= 0.0 && continuity_slack_mm >= 0.0 &&
        max_continuity_step_mm >= 0.0) ||
      !std::isfinite(max_excursion_mm + max_face_speed_mm_s + continuity_slack_mm + max_continuity_step_mm)) {
    throw InputError(
        "tracker: max_excursion_mm must be >= max_neutral_deviation_mm, and max_face_speed_mm_s, "
        "continuity_slack_mm and max_continuity_step_mm finite and >= 0");
  }
  if (!(anchor_outlier_mm >= 0.0) || !std::isfinite(anchor_outlier_mm)) {
    throw InputError("tracker: anchor_outlier_mm must be >= 0 (0 keeps every anchor)");
  }
  if (!(init_depth_cost_px_per_mm >= 0.0 && init_face_ball_factor > 0.0 && init_label_iterations >= 1)) {
    throw InputError(
        "tracker: init_depth_cost_px_per_mm must be >= 0, init_face_ball_factor > 0 and init_label_iterations >= 1");
  }
  if (rescue_rim_px < 0 || rescue_lost_frames < 0 || !(typical_area_rate > 0.0 && typical_area_rate <= 1.0)) {
    throw InputError("tracker: rescue_rim_px and rescue_lost_frames must be >= 0 and typical_area_rate in (0, 1]");
  }
  if (!(init_min_depth_mm > 0 && init_max_depth_mm > init_min_depth_mm)) {
    throw InputError("tracker: initialisation depth range must be increasing and > 0");
  }
  if (reinitialise_after_frames < 1) throw InputError("tracker: reinitialise_after_frames must be >= 1");
  if (!(poor_found_fraction > 0.0 && poor_found_fraction <= 1.0)) {
    throw InputError("tracker: poor_found_fraction must lie in (0, 1]");
  }
  if (recover_every_frames < 1) throw InputError("tracker: recover_every_frames must be >= 1");
  if (!(recover_max_rms_mm > 0.0) || !std::isfinite(recover_max_rms_mm)) {
    throw InputError("tracker: recover_max_rms_mm must be > 0");
  }
}

MarkerTracker::MarkerTracker(const StereoRig& rig, const ColourPredicate& predicate, MarkerTemplate templ,
                             const TrackerOptions& options)
    : rig_(rig),
      predicate_(predicate),
      template_(std::move(templ)),
      options_(options),
      detector_(&predicate_, options.blobs) {
  options_.Validate();
  rig_.Validate();
  template_.Validate();
  world_ = Eigen::Matrix3Xd::Zero(3, template_.size());
  reprojection_.assign(static_cast<size_t>(template_.size()), 0.0);
  typical_area_.assign(static_cast<size_t>(template_.size()), {0.0, 0.0});
  ForgetLastSeen();
}

void MarkerTracker::ForgetLastSeen() {
  last_in_head_ = Eigen::Matrix3Xd::Constant(3, template_.size(), std::numeric_limits<double>::quiet_NaN());
  last_seen_ns_.assign(static_cast<size_t>(template_.size()), 0);
}

void MarkerTracker::Reset() {
  initialised_ = false;
  all_lost_frames_ = 0;
  poor_frames_ = 0;
  excluded_anchor_ = -1;
  last_stamp_ns_[0] = last_stamp_ns_[1] = 0;
  typical_area_.assign(static_cast<size_t>(template_.size()), {0.0, 0.0});
  ForgetLastSeen();
  for (TemplateMarker& m : template_.markers) {
    m.lost = true;
    m.lost_frames = 0;
    m.velocity = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  }
}

void MarkerTracker::SetNeutral(const NeutralReference& neutral) {
  if (neutral.valid && neutral.in_head.cols() != template_.size()) {
    throw InputError("tracker: the neutral reference does not match the template's markers");
  }
  template_.neutral = neutral;
  ForgetLastSeen();  // the head frame is the neutral's: the last places were in another one
}

TrackingResult MarkerTracker::Track(const StereoFrame& frame_in) {
  if (frame_in.left.image.empty() || frame_in.right.image.empty()) {
    throw InputError("tracker: a stereo frame lacks an image");
  }
  // BGR images (image folders, videos, Motion-JPEG webcams) are converted to YUYV once and taken
  // to be decoded, with 4:2:0 chroma: the blob centroid then places each sticker by its luma
  // inside its chroma's footprint (ChromaSampling::kHalfBoth, docs/method.md §5.2).
  const StereoFrame* use = &frame_in;
  const CameraFrame* in[2] = {&frame_in.left, &frame_in.right};
  CameraFrame* out[2] = {&converted_.left, &converted_.right};
  bool converted[2];
  for (int v = 0; v < 2; ++v) {
    converted[v] = &AsTracked(in[v]->image, &out[v]->image, options_.decoded_chroma, &sampling_[v]) != &in[v]->image;
  }
  if (converted[0] || converted[1]) {
    for (int v = 0; v < 2; ++v) {
      if (!converted[v]) out[v]->image = in[v]->image;  // a mixed pair: the other view as it came
      out[v]->timestamp_ns = in[v]->timestamp_ns;
      out[v]->sequence = in[v]->sequence;
    }
    converted_.sequence = frame_in.sequence;
    use = &converted_;
  }
  const StereoFrame& frame = *use;
  TrackingResult result;
  if (!initialised_) {
    initialised_ = Initialise(frame, &result);
  } else {
    TrackStep(frame, &result);
  }
  last_stamp_ns_[0] = frame.left.timestamp_ns;
  last_stamp_ns_[1] = frame.right.timestamp_ns;
  Fill(&result);
  return result;
}

void MarkerTracker::Fill(TrackingResult* r) const {
  const int n = template_.size();
  r->initialised = initialised_;
  r->world = world_;
  r->lost.resize(n);
  r->left.resize(n);
  r->right.resize(n);
  r->reprojection_px = reprojection_;
  r->found = 0;
  for (int i = 0; i < n; ++i) {
    const TemplateMarker& m = template_.markers[i];
    r->lost[i] = !initialised_ || m.lost;
    r->left[i] = m.position[0];
    r->right[i] = m.position[1];
    if (!r->lost[i]) ++r->found;
  }
  if (initialised_) {
    std::ostringstream s;
    s << r->found << "/" << n << " markers tracked";
    r->status = s.str();
  }
}

bool MarkerTracker::Initialise(const StereoFrame& frame, TrackingResult* result) {
  const int n = template_.size();
  result->left_candidates = detector_.Detect(frame.left.image, {}, sampling_[0]);
  result->right_candidates = detector_.Detect(frame.right.image, {}, sampling_[1]);
  const auto& lb = result->left_candidates;
  const auto& rb = result->right_candidates;
  std::ostringstream status;
  if (static_cast<int>(lb.size()) < n || static_cast<int>(rb.size()) < n) {
    status << "waiting for " << n << " markers in both views (found " << lb.size() << " left, " << rb.size()
           << " right)";
    result->status = status.str();
    return false;
  }
  // Stereo pairs: epipolar distance, then again with a depth-consistency term.
  Eigen::MatrixXd cost =
      Eigen::MatrixXd::Constant(static_cast<Eigen::Index>(lb.size()), static_cast<Eigen::Index>(rb.size()), kForbidden);
  Eigen::MatrixXd depth = Eigen::MatrixXd::Zero(cost.rows(), cost.cols());
  std::vector<std::vector<TriangulatedPoint>> tri(lb.size(), std::vector<TriangulatedPoint>(rb.size()));
  for (size_t i = 0; i < lb.size(); ++i) {
    for (size_t j = 0; j < rb.size(); ++j) {
      const Eigen::Vector2d l(lb[i].x, lb[i].y), r(rb[j].x, rb[j].y);
      const double epi = rig_.EpipolarDistance(l, r);
      if (epi > options_.max_epipolar_px) continue;
      const TriangulatedPoint t = Triangulate(rig_, l, r, false);
      if (!t.valid) continue;
      const double z = t.point_in_world.z();
      if (z < options_.init_min_depth_mm || z > options_.init_max_depth_mm) continue;
      cost(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = epi;
      depth(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = z;
      tri[i][j] = t;
    }
  }
  std::vector<int> pairs = SolveAssignment(cost, kForbidden);
  std::vector<double> depths;
  for (size_t i = 0; i < pairs.size(); ++i) {
    if (pairs[i] >= 0) depths.push_back(depth(static_cast<Eigen::Index>(i), pairs[i]));
  }
  const double z_median = Quantile(depths, 0.5);
  Eigen::MatrixXd cost2 = cost;
  for (Eigen::Index i = 0; i < cost.rows(); ++i) {
    for (Eigen::Index j = 0; j < cost.cols(); ++j) {
      if (cost(i, j) < kForbidden) {
        cost2(i, j) += options_.init_depth_cost_px_per_mm * std::abs(depth(i, j) - z_median);
      }
    }
  }
  pairs = SolveAssignment(cost2, kForbidden);
  std::vector<std::pair<int, int>> stereo;
  for (size_t i = 0; i < pairs.size(); ++i) {
    if (pairs[i] >= 0) stereo.emplace_back(static_cast<int>(i), pairs[i]);
  }
  if (static_cast<int>(stereo.size()) < n) {
    status << "waiting: only " << stereo.size() << " of " << n
           << " markers pair up between the views (check the calibration)";
    result->status = status.str();
    return false;
  }
  Eigen::Matrix3Xd layout(3, n);
  for (int m = 0; m < n; ++m) layout.col(m) = template_.markers[m].layout;
  const Eigen::Vector3d cl = layout.rowwise().mean();
  // Keep the face: the largest set of points within a ball of the layout's size — blue things
  // elsewhere in the scene (a poster on the wall, a mug) pair up and triangulate too, but far
  // from the head. (A layout of coincident markers is given a radius of 1 mm.)
  {
    const double radius =
        options_.init_face_ball_factor * std::max(1.0, (layout.colwise() - cl).colwise().norm().maxCoeff());
    std::vector<Eigen::Vector3d> all;
    all.reserve(stereo.size());
    for (const auto& [li, ri] : stereo) all.push_back(tri[li][ri].point_in_world);
    auto near = [&](const Eigen::Vector3d& centre) {
      std::vector<int> in;
      for (size_t k = 0; k < all.size(); ++k) {
        if ((all[k] - centre).norm() <= radius) in.push_back(static_cast<int>(k));
      }
      return in;
    };
    std::vector<int> best;
    for (const Eigen::Vector3d& seed : all) {
      std::vector<int> in = near(seed);
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      for (int k : in) c += all[k];
      in = near(c / static_cast<double>(in.size()));  // recentred on the cluster
      if (in.size() > best.size()) best = in;
    }
    if (static_cast<int>(best.size()) < n) {
      status << "waiting: " << stereo.size() << " candidates pair up between the views but no " << n
             << " of them lie together like a face (within " << std::lround(radius) << " mm)";
      result->status = status.str();
      return false;
    }
    std::vector<std::pair<int, int>> kept;
    kept.reserve(best.size());
    for (int k : best) kept.push_back(stereo[k]);
    stereo = kept;
  }
  Eigen::Matrix3Xd points(3, static_cast<Eigen::Index>(stereo.size()));
  for (size_t k = 0; k < stereo.size(); ++k) {
    points.col(static_cast<Eigen::Index>(k)) = tri[stereo[k].first][stereo[k].second].point_in_world;
  }
  // Label: align the layout to the points (similarity), assign, refit, repeat.
  const Eigen::Vector3d cp = points.rowwise().mean();
  const double sl = std::sqrt((layout.colwise() - cl).colwise().squaredNorm().mean());
  const double sp = std::sqrt((points.colwise() - cp).colwise().squaredNorm().mean());
  Eigen::Matrix4d similarity = Eigen::Matrix4d::Identity();
  similarity.topLeftCorner<3, 3>() *= sl > 0 ? sp / sl : 1.0;
  similarity.topRightCorner<3, 1>() = cp - similarity.topLeftCorner<3, 3>() * cl;
  std::vector<int> label;
  double rms = 1e9;
  for (int it = 0; it < options_.init_label_iterations; ++it) {
    const Eigen::Matrix3Xd placed =
        (similarity.topLeftCorner<3, 3>() * layout).colwise() + similarity.topRightCorner<3, 1>();
    Eigen::MatrixXd c(n, points.cols());
    for (int m = 0; m < n; ++m) {
      for (Eigen::Index k = 0; k < points.cols(); ++k) c(m, k) = (placed.col(m) - points.col(k)).norm();
    }
    label = SolveAssignment(c, kForbidden);
    Eigen::Matrix3Xd src(3, n), dst(3, n);
    for (int m = 0; m < n; ++m) {
      src.col(m) = layout.col(m);
      dst.col(m) = points.col(label[m]);
    }
    similarity = Eigen::umeyama(src, dst, true);
    const Eigen::Matrix3Xd fitted =
        (similarity.topLeftCorner<3, 3>() * src).colwise() + similarity.topRightCorner<3, 1>();
    rms = std::sqrt((fitted - dst).colwise().squaredNorm().mean());
  }
  if (rms > options_.init_max_layout_rms_mm) {
    status << "waiting: the " << stereo.size() << " candidates do not look like the marker layout "
           << "(fit " << rms << " mm)";
    result->status = status.str();
    return false;
  }
  for (int m = 0; m < n; ++m) {
    TemplateMarker& tm = template_.markers[m];
    const auto [li, ri] = stereo[label[m]];
    tm.position = {Eigen::Vector2d(lb[li].x, lb[li].y), Eigen::Vector2d(rb[ri].x, rb[ri].y)};
    tm.velocity = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
    tm.lost = false;
    tm.lost_frames = 0;
    const TriangulatedPoint t = Triangulate(rig_, tm.position[0], tm.position[1], true);
    world_.col(m) = t.point_in_world;
    reprojection_[m] = t.reprojection_px;
  }
  ForgetLastSeen();  // new labels: nothing to go on from
  all_lost_frames_ = 0;
  return true;
}

// TrackStep's per-frame state, shared by its parts.
struct MarkerTracker::StepState {
  bool have_head = false;
  Eigen::Isometry3d world_from_head = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d head_from_world = Eigen::Isometry3d::Identity();
  std::vector<std::array<Eigen::Vector2d, 2>> predicted;  // per marker and view
  std::vector<double> radius;                             // per marker, the search region's half-size
  std::array<std::vector<PixelRect>, 2> rois;
  std::array<std::vector<int>, 2> assigned;  // per view and marker, its candidate (or −1)
};

void MarkerTracker::TrackStep(const StereoFrame& frame, TrackingResult* result) {
  const Image* images[2] = {&frame.left.image, &frame.right.image};
  StepState step;
  FitHeadModel(&step);
  PredictSearchRegions(&step);
  for (int v = 0; v < 2; ++v) FindCandidates(*images[v], v, &step, result);
  const int found = AcceptMarkers(frame, step, result);
  UpdateLossAndRecover(frame, found, result);
}

void MarkerTracker::FitHeadModel(StepState* step) {
  const int n = template_.size();
  // Head model: where each marker should be if the face were neutral (rigid fit of the tracked
  // anchors to their neutral head-frame positions). It is robust to one anchor an expression
  // moved: a plain fit tilts with a raised forehead sticker, and the error it puts on the
  // predictions and the neutral gate grows with the distance from the anchors — the chin of an
  // open-mouthed surprise was rejected and stayed lost for 1.4 s.
  if (template_.neutral.valid) {
    std::vector<bool> use(static_cast<size_t>(n), false);
    for (int a : template_.AnchorIndices()) use[a] = !template_.markers[a].lost;
    const RigidFit fit =
        FitRigidRobust(template_.neutral.in_head, world_, use, options_.anchor_outlier_mm, excluded_anchor_);
    excluded_anchor_ = fit.valid ? fit.excluded : -1;
    if (fit.valid) {
      step->have_head = true;
      step->world_from_head = fit.target_from_source;
      step->head_from_world = fit.target_from_source.inverse();
    }
  }
}

void MarkerTracker::PredictSearchRegions(StepState* step) const {
  const int n = template_.size();
  // Predictions and search regions per view.
  step->predicted.resize(static_cast<size_t>(n));
  step->radius.resize(static_cast<size_t>(n));
  for (int m = 0; m < n; ++m) {
    const TemplateMarker& tm = template_.markers[m];
    step->radius[m] = std::min(options_.max_search_radius_px,
                               options_.search_radius_px + options_.lost_radius_growth_px * tm.lost_frames);
    for (int v = 0; v < 2; ++v) {
      Eigen::Vector2d& predicted = step->predicted[m][v];
      if (!tm.lost) {
        predicted = tm.position[v] + tm.velocity[v];
      } else if (step->have_head) {
        // Where it was last seen relative to the head (an expression held while a sticker was
        // missed leaves it there, and its neutral place may now hold a neighbour: the lower lip
        // of an open jaw lies where the chin rests), else its neutral place.
        const bool seen = !std::isnan(last_in_head_(0, m));
        const Eigen::Vector3d x =
            step->world_from_head *
            Eigen::Vector3d(seen ? last_in_head_.col(m) : Eigen::Vector3d(template_.neutral.in_head.col(m)));
        predicted = v == 0 ? rig_.ProjectLeft(x) : rig_.ProjectRight(x);
      } else {
        predicted = tm.position[v];
      }
      step->rois[v].push_back(Around(predicted, step->radius[m]));
    }
  }
}

void MarkerTracker::FindCandidates(const Image& image, int v, StepState* step, TrackingResult* result) const {
  const int n = template_.size();
  // Candidates in the regions; one-to-one assignment per view.
  std::vector<Blob> blobs =
      detector_.Detect(image, options_.full_frame ? std::vector<PixelRect>{} : step->rois[v], sampling_[v]);
  Eigen::MatrixXd cost = Eigen::MatrixXd::Constant(n, static_cast<Eigen::Index>(blobs.size()), kForbidden);
  for (int m = 0; m < n; ++m) {
    for (size_t b = 0; b < blobs.size(); ++b) {
      const double d = (Eigen::Vector2d(blobs[b].x, blobs[b].y) - step->predicted[m][v]).norm();
      if (d <= step->radius[m]) cost(m, static_cast<Eigen::Index>(b)) = d;
    }
  }
  step->assigned[v] = SolveAssignment(cost, kForbidden);
  if (options_.rescue_contrast > 0.0) RescueFaded(image, v, &blobs, step);
  (v == 0 ? result->left_candidates : result->right_candidates) = std::move(blobs);
}

void MarkerTracker::RescueFaded(const Image& image, int v, std::vector<Blob>* blobs, StepState* step) const {
  const int n = template_.size();
  std::vector<int>& assigned = step->assigned[v];
  // A marker with no blob in its region may still be there, too faint for the predicate: a
  // webcam's compressed chroma blurs a small, obliquely seen sticker into the skin around it.
  // It is looked for again as a colour that differs from the region's own background toward
  // the predicate's hue (ColourPredicate::RelativeTo; a shadow only scales the skin's chroma).
  double hue = std::numeric_limits<double>::quiet_NaN();
  for (int m = 0; m < n; ++m) {
    // Only a track that goes on, near where it was going: found in the previous frame, or lost
    // for at most `rescue_lost_frames` and predicted where it was last seen relative to the head
    // (a sticker in the shadow of a lip that rolled out fades for a frame or two). The rescue
    // follows a sticker that faded, it does not search for one that is gone: lost for longer it
    // is more likely hidden, and the rescue then finds the piece a hand leaves of it.
    const TemplateMarker& tm = template_.markers[m];
    if (assigned[m] >= 0) continue;
    if (tm.lost && (tm.lost_frames > options_.rescue_lost_frames || std::isnan(last_in_head_(0, m)))) continue;
    if (std::isnan(hue)) hue = predicate_.MeanHue();
    if (std::isnan(hue)) break;
    const Eigen::Vector2d& predicted = step->predicted[m][v];
    const PixelRect r = Around(predicted, options_.search_radius_px);
    std::uint8_t u_bg = 128, v_bg = 128;
    if (!MedianChroma(image, r, &u_bg, &v_bg)) continue;
    const ColourPredicate relative = predicate_.RelativeTo(u_bg, v_bg, hue, options_.rescue_contrast,
                                                           options_.rescue_angle_deg * std::numbers::pi / 180.0);
    const BlobDetector rescue(&relative, options_.blobs);
    int best = -1;
    double best_d = options_.search_radius_px;
    const std::vector<Blob> found = rescue.Detect(image, {r}, sampling_[v]);
    for (size_t b = 0; b < found.size(); ++b) {
      const double d = (Eigen::Vector2d(found[b].x, found[b].y) - predicted).norm();
      // Not another sticker's blob (or its rim).
      const bool taken = std::any_of(blobs->begin(), blobs->end(), [&](const Blob& o) {
        const int rim = options_.rescue_rim_px;
        return found[b].x >= o.bbox.x0 - rim && found[b].x <= o.bbox.x1 + rim && found[b].y >= o.bbox.y0 - rim &&
               found[b].y <= o.bbox.y1 + rim;
      });
      if (d <= best_d && !taken) best = static_cast<int>(b), best_d = d;
    }
    if (best >= 0) {
      blobs->push_back(found[static_cast<size_t>(best)]);
      assigned[m] = static_cast<int>(blobs->size()) - 1;
    }
  }
}

int MarkerTracker::AcceptMarkers(const StereoFrame& frame, const StepState& step, TrackingResult* result) {
  const int n = template_.size();
  const std::array<std::vector<int>, 2>& assigned = step.assigned;
  const ViewTiming timing = TimingAtLeft(frame, last_stamp_ns_, options_);
  // Accept a marker with both views, the epipolar constraint, a small reprojection error and
  // (with a head model) a plausible distance from its neutral position.
  int found = 0;
  for (int m = 0; m < n; ++m) {
    TemplateMarker& tm = template_.markers[m];
    bool ok = assigned[0][m] >= 0 && assigned[1][m] >= 0;
    Eigen::Vector2d l, r;
    TriangulatedPoint t;
    if (ok) {
      const Blob& bl = result->left_candidates[assigned[0][m]];
      const Blob& br = result->right_candidates[assigned[1][m]];
      l = {bl.x, bl.y};
      r = {br.x, br.y};
    }
    // Both views at the left's instant (a marker tracked in the previous frame has a velocity);
    // `l` and `r` stay the measured positions for the track itself.
    Eigen::Vector2d l_at_left = l, r_at_left = r;
    if (ok && timing.align && !tm.lost) {
      l_at_left = l - (l - tm.position[0]) * (timing.Delay(0, l.y()) / timing.step_s[0]);
      r_at_left = r - (r - tm.position[1]) * (timing.Delay(1, r.y()) / timing.step_s[1]);
    }
    // A sticker that suddenly shows a fraction of its usual area is partly hidden (a hand, the
    // lip rolling over it): the visible piece's centroid is not the sticker's centre.
    if (ok && typical_area_[m][0] > 0.0) {
      ok = result->left_candidates[assigned[0][m]].area >= options_.partial_area_fraction * typical_area_[m][0] &&
           result->right_candidates[assigned[1][m]].area >= options_.partial_area_fraction * typical_area_[m][1];
    }
    if (ok) ok = rig_.EpipolarDistance(l_at_left, r_at_left) <= options_.max_epipolar_px;
    if (ok) {
      t = Triangulate(rig_, l_at_left, r_at_left, true);
      ok = t.valid && t.reprojection_px <= options_.max_reprojection_px;
    }
    Eigen::Vector3d in_head = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    if (ok && step.have_head) {
      in_head = step.head_from_world * t.point_in_world;
      ok = ContinuousOrNearNeutral(m, in_head, frame.left.timestamp_ns);
    }
    if (ok) {
      for (int v = 0; v < 2; ++v) {
        const Eigen::Vector2d p = v == 0 ? l : r;
        tm.velocity[v] = tm.lost ? Eigen::Vector2d::Zero() : Eigen::Vector2d(p - tm.position[v]);
        tm.position[v] = p;
      }
      for (int v = 0; v < 2; ++v) {
        const double area =
            (v == 0 ? result->left_candidates[assigned[0][m]] : result->right_candidates[assigned[1][m]]).area;
        double& typical = typical_area_[m][v];
        typical = typical > 0.0 ? typical + options_.typical_area_rate * (area - typical) : area;
      }
      tm.lost = false;
      tm.lost_frames = 0;
      last_in_head_.col(m) = in_head;  // NaN without a head model: no continuity to go on from
      last_seen_ns_[m] = frame.left.timestamp_ns;
      world_.col(m) = t.point_in_world;
      reprojection_[m] = t.reprojection_px;
      ++found;
    } else {
      tm.lost = true;
      ++tm.lost_frames;
      tm.velocity = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
      reprojection_[m] = 0.0;
    }
  }
  return found;
}

bool MarkerTracker::ContinuousOrNearNeutral(int m, const Eigen::Vector3d& in_head, std::int64_t stamp_ns) const {
  const double from_neutral = (in_head - template_.neutral.in_head.col(m)).norm();
  if (from_neutral <= options_.max_neutral_deviation_mm) return true;
  if (from_neutral > options_.max_excursion_mm || std::isnan(last_in_head_(0, m))) return false;
  const double since_s = 1e-9 * static_cast<double>(std::max<std::int64_t>(0, stamp_ns - last_seen_ns_[m]));
  const double step_mm =
      std::min(options_.max_continuity_step_mm, options_.continuity_slack_mm + options_.max_face_speed_mm_s * since_s);
  return (in_head - last_in_head_.col(m)).norm() <= step_mm;
}

void MarkerTracker::UpdateLossAndRecover(const StereoFrame& frame, int found, TrackingResult* result) {
  const int n = template_.size();
  all_lost_frames_ = found == 0 ? all_lost_frames_ + 1 : 0;
  // Poor: a quarter of the markers lost (poor_found_fraction), or (with a neutral reference)
  // fewer than three anchors — then nothing checks the labels, and after a jump of the head the
  // search regions can hold the wrong stickers (measured after a jump: 10 of 13 "tracked" for a
  // second with the head model lost; once it came back, its gate rejected all but 3 of them).
  constexpr int kFrameAnchors = 3;  // a rigid frame's fewest points
  int anchors_found = 0;
  for (int a : template_.AnchorIndices()) anchors_found += !template_.markers[a].lost;
  const bool poor =
      found < options_.poor_found_fraction * n || (template_.neutral.valid && anchors_found < kFrameAnchors);
  poor_frames_ = poor ? poor_frames_ + 1 : 0;
  if (all_lost_frames_ >= options_.reinitialise_after_frames) {
    Reset();
    result->status = "every marker lost: re-initialising";
  } else if (poor_frames_ >= options_.reinitialise_after_frames && poor_frames_ % options_.recover_every_frames == 0) {
    // A loss that does not heal (the whole head jumped, a cut in the video, labels confused by a
    // fast movement: the regions of interest then search where the markers are not). Every
    // recover_every_frames a fresh initialisation is tried on a copy; it replaces the tracks only when every
    // marker is found and, with a neutral reference, the new labels fit it rigidly (so a hand
    // still over the face or blue clutter cannot relabel the markers).
    MarkerTracker fresh(*this);
    TrackingResult probe;
    if (fresh.Initialise(frame, &probe) && fresh.ConsistentWithNeutral()) {
      template_ = fresh.template_;
      world_ = fresh.world_;
      ForgetLastSeen();  // new labels: nothing to go on from
      reprojection_ = fresh.reprojection_;
      poor_frames_ = 0;
      result->left_candidates = std::move(probe.left_candidates);
      result->right_candidates = std::move(probe.right_candidates);
      result->status = "markers recovered by re-initialising";
    }
  }
}

bool MarkerTracker::ConsistentWithNeutral() const {
  if (!template_.neutral.valid) return true;
  const int n = template_.size();
  std::vector<bool> use(static_cast<size_t>(n), false);
  for (int a : template_.AnchorIndices()) use[a] = true;
  const RigidFit fit = FitRigidRobust(template_.neutral.in_head, world_, use, options_.anchor_outlier_mm);
  if (!fit.valid || fit.rms > options_.recover_max_rms_mm) return false;
  for (int m = 0; m < n; ++m) {
    const Eigen::Vector3d expected = fit.target_from_source * Eigen::Vector3d(template_.neutral.in_head.col(m));
    if ((world_.col(m) - expected).norm() > options_.max_neutral_deviation_mm) return false;
  }
  return true;
}

}  // namespace facecap
