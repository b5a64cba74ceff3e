#include "pipeline/pipeline.h"

#include <chrono>
#include <cmath>
#include <sstream>
#include <tuple>

#include "muscle/eyes.h"
#include "tracking/head_frame.h"
#include "util/error.h"

namespace facecap {
namespace {

using Clock = std::chrono::steady_clock;
double Us(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::micro>(b - a).count(); }

// The tracker's head model leaves out the same moved anchor as the pipeline's head frame.
TrackerOptions TrackerOptionsFor(const PipelineOptions& options) {
  TrackerOptions t = options.tracker;
  t.anchor_outlier_mm = options.anchor_outlier_mm;
  return t;
}

}  // namespace

PipelineOptions::PipelineOptions() {
  ik.method = IkMethod::kDampedLeastSquares;
  ik.lambda_temporal = 0.02;
  ik.lambda_regularise = 1e-4;
}

void PipelineOptions::Validate() const {
  tracker.Validate();
  eyes.Validate();
  filter.Validate();
  rbf.Validate();
  ik.Validate();
  if (!(neutral_seconds > 0.0)) throw InputError("pipeline: neutral_seconds must be > 0");
  if (!(neutral_min_seen_fraction > 0.0 && neutral_min_seen_fraction <= 1.0)) {
    throw InputError("pipeline: neutral_min_seen_fraction must lie in (0, 1]");
  }
  if (!(neutral_max_spread_mm > 0.0)) throw InputError("pipeline: neutral_max_spread_mm must be > 0");
  if (!(neutral_noise_factor >= 1.0) || !std::isfinite(neutral_noise_factor)) {
    throw InputError("pipeline: neutral_noise_factor must be >= 1");
  }
  if (!(anchor_reference_s > 0.0) || !std::isfinite(anchor_reference_s)) {
    throw InputError("pipeline: anchor_reference_s must be > 0 (seconds)");
  }
  if (!(fps > 0.0)) throw InputError("pipeline: fps must be > 0");
  if (!(head_pose_process_noise > 0.0) || !std::isfinite(head_pose_process_noise)) {
    throw InputError("pipeline: head_pose_process_noise must be > 0 (mm²/s³)");
  }
  if (!(anchor_outlier_mm >= 0.0) || !std::isfinite(anchor_outlier_mm)) {
    throw InputError("pipeline: anchor_outlier_mm must be >= 0 (0 keeps every anchor)");
  }
}

namespace {

// The head pose's filter is the markers' with the head's own (larger) accelerations.
FilterOptions HeadPoseFilterOptions(const PipelineOptions& options) {
  FilterOptions f = options.filter;
  f.process_noise = options.head_pose_process_noise;
  return f;
}

}  // namespace

std::vector<bool> FrameRecord::Found() const {
  std::vector<bool> found(lost.size());
  for (std::size_t j = 0; j < lost.size(); ++j) found[j] = !lost[j];
  return found;
}

MarkerTemplate TemplateForFace(const FaceModel& face) {
  MarkerTemplate t;
  t.face = face.name;
  for (const MarkerSpec& m : face.rig.markers) {
    TemplateMarker tm;
    tm.name = m.name;
    tm.anchor = m.role == MarkerRole::kAnchor;
    tm.vertex = m.vertex;
    const Eigen::Vector3d p = face.neutral.col(m.vertex) * face.mm_per_unit;
    tm.layout = Eigen::Vector3d(p.x(), -p.y(), -p.z());
    t.markers.push_back(tm);
  }
  t.Validate();
  return t;
}

Pipeline::Pipeline(const LoadedFace* face, const StereoRig& rig, const ColourPredicate& predicate,
                   const MarkerTemplate& marker_template, const PipelineOptions& options)
    : face_(face),
      rig_(rig),
      options_(options),
      tracker_(rig, predicate, marker_template, TrackerOptionsFor(options)),
      filter_(marker_template.size(), options.filter),
      pose_filter_(marker_template.size(), HeadPoseFilterOptions(options)),
      deformer_(&face->face),
      ik_(&deformer_, BindMarkers(deformer_, face->face.rig.markers)) {
  options_.Validate();
  const MarkerTemplate& t = tracker_.marker_template();
  if (t.size() != static_cast<int>(face->face.rig.markers.size())) {
    throw InputError("the marker template has " + std::to_string(t.size()) + " markers but face '" + face->face.name +
                     "' has " + std::to_string(face->face.rig.markers.size()) + "; use a template made for this face");
  }
  for (int i = 0; i < t.size(); ++i) {
    if (t.markers[i].name != face->face.rig.markers[i].name) {
      throw InputError("the marker template's marker " + std::to_string(i) + " is '" + t.markers[i].name +
                       "' but face '" + face->face.name + "' calls it '" + face->face.rig.markers[i].name +
                       "'; use a template made for this face");
    }
  }
  if (!t.face.empty() && t.face != face->face.name) {
    throw InputError("the marker template was made for face '" + t.face + "', not '" + face->face.name + "'");
  }
  // Faces share the standard marker names, so a template made for another face (or before the
  // markers were moved) is told apart by the vertices its markers are bound to.
  for (int i = 0; i < t.size(); ++i) {
    const int vertex = t.markers[i].vertex;
    const int expected = face->face.rig.markers[i].vertex;
    if (vertex >= 0 && vertex != expected) {
      throw InputError("the marker template binds '" + t.markers[i].name + "' to vertex " + std::to_string(vertex) +
                       " but face '" + face->face.name + "' has it on vertex " + std::to_string(expected) + " (of " +
                       std::to_string(face->face.VertexCount()) +
                       "); the template was made for another face: make a new one for this face");
    }
  }
  base_muscle_prior_mm2_ = options_.ik.muscle_prior_mm2;
  base_prior_ = options_.ik.prior;
  anchors_ = t.AnchorIndices();
  expression_ = std::make_unique<ExpressionEstimator>(&deformer_, face->presets, options.expression);
  dofs_ = face->face.NeutralDofs();
  if (t.neutral.valid) FinishNeutral(t.neutral);
}

void Pipeline::Reset() {
  tracker_.Reset();
  filter_.Reset();
  pose_filter_.Reset();
  filter_gap_s_ = 0.0;
  neutral_ = NeutralReference{};
  neutral_samples_.clear();
  last_head_.resize(3, 0);
  last_head_from_world_ = Eigen::Isometry3d::Identity();
  excluded_anchor_ = -1;
  anchor_reference_.resize(3, 0);
  map_ = RbfMap();
  eye_tracker_.reset();
  dofs_ = face_->face.NeutralDofs();
  last_time_s_ = -1.0;
  marker_frames_ = 0;
}

void Pipeline::SetNeutral(const NeutralReference& neutral) {
  if (!neutral.valid || neutral.in_head.cols() != tracker_.marker_template().size()) {
    throw InputError("neutral reference does not match the template's markers");
  }
  FinishNeutral(neutral);
}

void Pipeline::SetPerformer(const PerformerModel& performer) {
  if (performer.empty()) {
    ik_.SetCorrection(Eigen::MatrixXd());
    expression_->SetCorrection(Eigen::MatrixXd());
    options_.ik.muscle_prior_mm2 = base_muscle_prior_mm2_;
    options_.ik.prior = base_prior_;
    return;
  }
  performer.CheckFor(face_->face, ik_.bindings(), "the performer model");
  ik_.SetCorrection(performer.correction);
  expression_->SetCorrection(performer.correction);
  options_.ik.muscle_prior_mm2 = std::max(base_muscle_prior_mm2_, performer.muscle_prior_mm2);
  options_.ik.prior = performer.preset_prior
                          ? std::make_shared<const DofPrior>(PresetPrior(
                                face_->face, face_->presets, options_.ik.muscle_prior_mm2, performer.prior_along))
                          : base_prior_;
}

void Pipeline::FinishNeutral(const NeutralReference& neutral) {
  neutral_ = neutral;
  neutral_anchor_frame_ = neutral.in_head;
  anchor_reference_ = neutral_anchor_frame_;
  tracker_.SetNeutral(neutral);
  // A new neutral is a new head frame: every marker's filter starts again, with each marker's
  // noise along each head-frame axis for the IMM filter (a template saved before the per-axis
  // spread was kept spreads its 3-D figure evenly).
  const auto markers = static_cast<Eigen::Index>(tracker_.marker_template().size());
  filter_.Reset();
  pose_filter_.Reset();
  filter_gap_s_ = 0.0;
  Eigen::Matrix3Xd noise = Eigen::Matrix3Xd::Constant(3, markers, std::nan(""));  // the default σ
  if (neutral.axis_spread_mm.cols() == markers) {
    noise = neutral.axis_spread_mm;
  } else if (neutral.spread_mm.size() == markers) {
    noise = (neutral.spread_mm / std::sqrt(3.0)).transpose().replicate<3, 1>();
  }
  filter_.SetMeasurementNoise(noise);
  pose_filter_.SetMeasurementNoise(noise);
  const FaceModel& face = face_->face;
  Eigen::Matrix3Xd values(3, static_cast<Eigen::Index>(face.rig.markers.size()));
  for (size_t j = 0; j < face.rig.markers.size(); ++j) {
    values.col(static_cast<Eigen::Index>(j)) = face.neutral.col(face.rig.markers[j].vertex);
  }
  map_ = RbfMap::Fit(neutral.in_head, values, options_.rbf);
}

bool Pipeline::HeadFromWorld(const Eigen::Matrix3Xd& world, const std::vector<bool>& found, double dt,
                             Eigen::Isometry3d* head_from_world) {
  if (options_.head_frame == HeadFrameMode::kPaper) {
    if (anchors_.size() < 4) return false;
    for (int i = 0; i < 4; ++i) {
      if (!found[anchors_[i]]) return false;
    }
    *head_from_world =
        PaperHeadFrame(world.col(anchors_[0]), world.col(anchors_[1]), world.col(anchors_[2]), world.col(anchors_[3]))
            .inverse();
    return true;
  }
  std::vector<bool> use(found.size(), false);
  int seen = 0;
  for (int a : anchors_) {
    use[a] = found[a];
    seen += found[a];
  }
  if (anchor_reference_.cols() != world.cols()) anchor_reference_ = neutral_anchor_frame_;
  if (seen == 3) {
    // Three anchors fix the frame but cannot show which of them has moved: fit them to where
    // they were last seen, not to the neutral (a forehead raised by the brows would tilt the
    // frame and move the chin by millimetres).
    excluded_anchor_ = -1;
    const RigidFit fit = FitRigid(world, anchor_reference_, use);
    if (!fit.valid) return false;
    *head_from_world = fit.target_from_source;
    return true;
  }
  const RigidFit fit = FitRigidRobust(world, neutral_anchor_frame_, use, options_.anchor_outlier_mm, excluded_anchor_);
  excluded_anchor_ = fit.valid ? fit.excluded : -1;
  if (!fit.valid) return false;
  *head_from_world = fit.target_from_source;
  if (seen >= 4) {
    // A running mean over anchor_reference_s: the noise of one frame would otherwise stay in the
    // reference for as long as an anchor is lost, while an expression moves an anchor over ~0.5 s.
    const double a = std::clamp(dt / (options_.anchor_reference_s + dt), 0.0, 1.0);
    for (int i : anchors_) {
      if (!found[i]) continue;
      const Eigen::Vector3d now = *head_from_world * world.col(i);
      anchor_reference_.col(i) =
          anchor_reference_.col(i).allFinite() ? (1.0 - a) * anchor_reference_.col(i) + a * now : now;
    }
  }
  return true;
}

void Pipeline::CollectNeutral(const Eigen::Matrix3Xd& world, const std::vector<bool>& found, FrameRecord* r) {
  const int n = static_cast<int>(found.size());
  constexpr int kMinNeutralFrames = 2;  // a spread, and two halves to compare, need two
  const int needed =
      std::max(kMinNeutralFrames, static_cast<int>(std::lround(options_.neutral_seconds * options_.fps)));
  const MarkerTemplate& templ = tracker_.marker_template();
  Eigen::Isometry3d head_from_world;
  if (neutral_samples_.empty()) {
    // The head frame is defined by the first neutral frame: the paper's anchor frame when the
    // four anchors are seen, otherwise centred on the seen anchors with the camera's axes.
    int seen = 0;
    for (int a : anchors_) seen += found[a];
    if (seen < 3) {
      r->status = "neutral capture: waiting for at least 3 anchors";
      return;
    }
    bool all4 = anchors_.size() >= 4;
    for (size_t i = 0; i < 4 && all4; ++i) all4 = found[anchors_[i]];
    if (all4) {
      head_from_world =
          PaperHeadFrame(world.col(anchors_[0]), world.col(anchors_[1]), world.col(anchors_[2]), world.col(anchors_[3]))
              .inverse();
    } else {
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      for (int a : anchors_) {
        if (found[a]) c += world.col(a);
      }
      head_from_world = Eigen::Isometry3d::Identity();
      head_from_world.translation() = -c / static_cast<double>(seen);
    }
    neutral_anchor_frame_ = head_from_world * world;
    neutral_seen_.assign(static_cast<size_t>(n), 0);
    for (int i = 0; i < n; ++i) {
      if (!found[i]) neutral_anchor_frame_.col(i).setConstant(std::nan(""));
    }
  } else if (!HeadFromWorld(world, found, /*dt=*/0.0, &head_from_world)) {  // no reference update
    r->status = "neutral capture: fewer than 3 anchors seen in this frame";
    return;
  }
  Eigen::Matrix3Xd sample = head_from_world * world;
  for (int i = 0; i < n; ++i) {
    if (found[i]) {
      ++neutral_seen_[i];
      // A marker missing from the first frame joins the reference frame when first seen.
      if (!neutral_anchor_frame_.col(i).allFinite()) neutral_anchor_frame_.col(i) = sample.col(i);
    } else {
      sample.col(i).setConstant(std::nan(""));
    }
  }
  neutral_samples_.push_back(sample);
  r->head_mm = sample;
  r->head_from_world = head_from_world;
  last_head_from_world_ = head_from_world;
  std::ostringstream s;
  s << "neutral capture: hold a neutral face still (" << neutral_samples_.size() << "/" << needed << ")";
  r->status = s.str();
  if (static_cast<int>(neutral_samples_.size()) < needed) return;

  // Per marker: mean over the frames it was seen in, its spread, and the drift between the means
  // of the first and second half of the capture (a moving face drifts; sensor noise alone
  // scatters single frames by a millimetre or two, so the spread is not the test).
  NeutralReference neutral;
  neutral.frames = needed;
  neutral.in_head = Eigen::Matrix3Xd::Zero(3, n);
  neutral.spread_mm = Eigen::VectorXd::Zero(n);
  neutral.axis_spread_mm = Eigen::Matrix3Xd::Zero(3, n);
  const size_t half = neutral_samples_.size() / 2;
  double worst_drift = 0.0, worst_spread = 0.0;
  int worst_marker = 0;
  std::string problem;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero(), first = sum, second = sum;
    int count = 0, c1 = 0, c2 = 0;
    for (size_t k = 0; k < neutral_samples_.size(); ++k) {
      const Eigen::Vector3d p = neutral_samples_[k].col(i);
      if (!p.allFinite()) continue;
      sum += p;
      ++count;
      (k < half ? first : second) += p;
      ++(k < half ? c1 : c2);
    }
    if (count < static_cast<int>(options_.neutral_min_seen_fraction * needed) || c1 == 0 || c2 == 0) {
      problem = "neutral capture: marker '" + templ.markers[i].name + "' was seen in only " + std::to_string(count) +
                " of " + std::to_string(needed) + " frames; make sure every sticker is visible to both cameras";
      break;
    }
    neutral.in_head.col(i) = sum / count;
    Eigen::Vector3d se = Eigen::Vector3d::Zero();
    for (const Eigen::Matrix3Xd& m : neutral_samples_) {
      if (m.col(i).allFinite()) se += (m.col(i) - neutral.in_head.col(i)).cwiseAbs2();
    }
    neutral.spread_mm[i] = std::sqrt(se.sum() / count);
    neutral.axis_spread_mm.col(i) = (se / count).cwiseSqrt();
    const double drift = (first / c1 - second / c2).norm();
    if (drift > worst_drift) {
      worst_drift = drift;
      worst_marker = i;
    }
    worst_spread = std::max(worst_spread, neutral.spread_mm[i]);
  }
  neutral_samples_.clear();
  if (!problem.empty()) {
    r->status = problem;
    return;
  }
  if (worst_drift > options_.neutral_max_spread_mm ||
      worst_spread > options_.neutral_noise_factor * options_.neutral_max_spread_mm) {
    std::ostringstream msg;
    msg << "neutral rejected: marker '" << templ.markers[worst_marker].name << "' moved "
        << std::max(worst_drift, worst_spread) << " mm (limit " << options_.neutral_max_spread_mm
        << " mm); hold still, capturing again";
    r->status = msg.str();
    return;
  }
  neutral.valid = true;
  FinishNeutral(neutral);
  r->status = "neutral captured";
}

double Pipeline::StepTime(double time_s) {
  const double dt = last_time_s_ >= 0.0 && time_s > last_time_s_ ? time_s - last_time_s_ : 1.0 / options_.fps;
  last_time_s_ = time_s;
  return dt;
}

FrameRecord Pipeline::Process(const StereoFrame& frame) {
  const auto t0 = Clock::now();
  FrameRecord r;
  r.sequence = frame.sequence;
  // The instant the markers are measured at: the left camera's when the tracker brings the right
  // view to it (TrackerOptions::align_views), else the pair's mean.
  const std::int64_t stamp_ns = options_.tracker.align_views ? frame.left.timestamp_ns : frame.timestamp_ns();
  r.time_s = stamp_ns != 0 ? stamp_ns * 1e-9 : static_cast<double>(frame.sequence) / options_.fps;
  const double dt = StepTime(r.time_s);

  for (const auto& [view, image, camera] :
       {std::tuple{"left", &frame.left.image, &rig_.left}, std::tuple{"right", &frame.right.image, &rig_.right}}) {
    if (!image->empty() && (image->width != camera->width || image->height != camera->height)) {
      throw InputError(std::string("the ") + view + " camera delivers " + std::to_string(image->width) + "x" +
                       std::to_string(image->height) + " images but the calibration is for " +
                       std::to_string(camera->width) + "x" + std::to_string(camera->height) +
                       " (a calibration from another rig?); calibrate this rig or load its calibration");
    }
  }
  r.tracking_result = tracker_.Track(frame);
  const auto t1 = Clock::now();
  r.times.tracking_us = Us(t0, t1);
  const TrackingResult& tr = r.tracking_result;
  r.tracking = tr.initialised;
  r.lost = tr.lost;
  r.reprojection_px = tr.reprojection_px;
  r.dofs = dofs_;
  r.status = tr.status;
  const int n = static_cast<int>(tr.lost.size());
  std::vector<bool> found(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) found[i] = !tr.lost[i];

  r.world_mm = tr.world;
  r.head_mm = Eigen::Matrix3Xd::Constant(3, n, std::nan(""));
  if (!tr.initialised) {
    r.times.total_us = Us(t0, Clock::now());
    return r;
  }
  const size_t samples_before = neutral_samples_.size();
  const bool neutral_before = neutral_.valid;
  SolveMarkers(found, dt, t0, t1, &r);
  TrackGaze(frame, samples_before, neutral_before, &r);
  return r;
}

std::vector<EyeGeometry> Pipeline::EyesInHead(const Eigen::Matrix3Xd& head_mm, const std::vector<bool>& found) const {
  const FaceModel& face = face_->face;
  // Least squares head = A · model + b over the markers seen (a face's proportions differ from
  // the performer's; an affine map takes them up, and any four markers not in one plane fix it).
  std::vector<int> use;
  for (size_t j = 0; j < face.rig.markers.size() && j < found.size(); ++j) {
    if (found[j] && head_mm.col(static_cast<Eigen::Index>(j)).allFinite()) use.push_back(static_cast<int>(j));
  }
  std::vector<EyeGeometry> eyes;
  if (use.size() < 4) return eyes;
  Eigen::MatrixXd m(static_cast<Eigen::Index>(use.size()), 4);
  Eigen::MatrixXd h(static_cast<Eigen::Index>(use.size()), 3);
  for (size_t k = 0; k < use.size(); ++k) {
    const auto row = static_cast<Eigen::Index>(k);
    m.row(row) << face.neutral.col(face.rig.markers[static_cast<size_t>(use[k])].vertex).transpose(), 1.0;
    h.row(row) = head_mm.col(use[k]).transpose();
  }
  const Eigen::MatrixXd x = m.colPivHouseholderQr().solve(h);  // 4 × 3: [Aᵀ; bᵀ]
  const Eigen::Matrix3d a = x.topRows<3>().transpose();
  const Eigen::Vector3d b = x.row(3).transpose();
  if (!a.allFinite() || std::abs(a.determinant()) < 1e-12) return eyes;
  // The model's axes seen from the head frame: the rotation nearest A⁻¹ (its polar factor).
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(a.inverse(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d rotation = svd.matrixU() * svd.matrixV().transpose();
  if (rotation.determinant() < 0.0) return eyes;  // a mirrored face: no gaze axes
  const double s = face.mm_per_unit;
  if (open_shares_.size() != face.rig.eyes.size()) {
    // Over the face's gaze range every 0.1 rad, bilinear between (toward a corner the share halves
    // within 0.15 rad; a 0.05 rad grid reads the blinks no better).
    open_shares_.assign(face.rig.eyes.size(), OpenPupilShares{});
    const GazeLimits& g = face.rig.gaze;
    constexpr double kStep = 0.1;
    OpenPupilShares grid;
    grid.step = kStep;
    grid.yaw_min = g.yaw_min_rad;
    grid.pitch_min = g.pitch_min_rad;
    grid.yaws = 1 + static_cast<int>(std::ceil((g.yaw_max_rad - g.yaw_min_rad) / kStep - 1e-9));
    grid.pitches = 1 + static_cast<int>(std::ceil((g.pitch_max_rad - g.pitch_min_rad) / kStep - 1e-9));
    std::vector<double> yaws, pitches;
    for (int i = 0; i < grid.yaws; ++i) yaws.push_back(grid.yaw_min + i * kStep);
    for (int i = 0; i < grid.pitches; ++i) pitches.push_back(grid.pitch_min + i * kStep);
    for (size_t e = 0; e < face.rig.eyes.size(); ++e) {
      if (!face.rig.eyes[e].lid.valid()) continue;  // no lid: no closure to read
      const int eye = static_cast<int>(e);
      const double ahead = OpenPupilUpperShare(deformer_, eye, 0.0, 0.0);
      if (!(ahead > 0.0)) continue;  // the lids hide the pupil even looking ahead: nothing to scale
      grid.share = OpenPupilUpperShares(deformer_, eye, yaws, pitches);
      for (double& v : grid.share) v /= ahead;
      open_shares_[e] = grid;
    }
  }
  for (size_t e = 0; e < face.rig.eyes.size(); ++e) {
    const EyeSpec& spec = face.rig.eyes[e];
    EyeGeometry eye;
    eye.open_shares = open_shares_[e];
    eye.name = spec.name;
    eye.centre_in_head = a * spec.centre + b;
    eye.model_from_head = rotation;
    eye.radius_mm = spec.radius * s;
    eye.iris_radius_mm = spec.iris_radius * s;
    eye.pupil_radius_mm = spec.pupil_radius * s;
    eyes.push_back(eye);
  }
  return eyes;
}

void Pipeline::TrackGaze(const StereoFrame& frame, size_t samples_before, bool neutral_before, FrameRecord* r) {
  const FaceModel& face = face_->face;
  if (!options_.track_gaze || !face.HasGaze()) return;
  const auto t0 = Clock::now();
  const bool sampled = neutral_samples_.size() == samples_before + 1;
  const bool finished = !neutral_before && neutral_.valid;
  if ((sampled && samples_before == 0) || (neutral_.valid && !eye_tracker_)) {
    // A capture starts (again), or a neutral came from a file: the eyes from the markers.
    const bool from_frame = sampled || finished;
    std::vector<bool> all(static_cast<size_t>(neutral_.in_head.cols()), true);
    const std::vector<EyeGeometry> eyes =
        from_frame ? EyesInHead(r->head_mm, r->Found()) : EyesInHead(neutral_.in_head, all);
    eye_tracker_ = eyes.empty() ? nullptr : std::make_unique<EyeTracker>(rig_, eyes, options_.eyes);
    lid_time_s_ = -1.0;
  }
  if (!eye_tracker_) return;
  const Eigen::Isometry3d world_from_head = r->head_from_world.inverse();
  if (sampled || finished) eye_tracker_->AddNeutralFrame(frame, world_from_head);
  if (finished) {
    const std::string message = eye_tracker_->FinishNeutral();
    if (!message.empty()) r->status += "; " + message;
  }
  if (neutral_.valid && r->outcome == FrameOutcome::kSolved) {
    r->gaze = eye_tracker_->Measure(frame, world_from_head);
    // The gaze and lid DOFs are the eyes' alone (the IK leaves them free): set, within the face's
    // range; the gaze held while no pupil shows (a blink), the lids no faster than a lid swings.
    std::vector<int> set;
    if (r->gaze.valid) {
      dofs_[face.GazeYawDof()] = r->gaze.yaw;
      dofs_[face.GazePitchDof()] = r->gaze.pitch;
      set = {face.GazeYawDof(), face.GazePitchDof()};
    }
    const double lid_dt = lid_time_s_ >= 0.0 ? r->time_s - lid_time_s_ : 0.0;
    for (int e = 0; e < static_cast<int>(r->gaze.eyes.size()) && e < static_cast<int>(face.rig.eyes.size()); ++e) {
      const int lid = face.LidDof(e);
      if (lid < 0 || !r->gaze.eyes[static_cast<size_t>(e)].closure_valid) continue;
      dofs_[lid] = LimitLidSwing(dofs_[lid], r->gaze.eyes[static_cast<size_t>(e)].closure, lid_dt,
                                 options_.eyes.min_lid_swing_s);
      set.push_back(lid);
      lid_time_s_ = r->time_s;
    }
    dofs_ = face.ClampDofs(dofs_);
    for (int k : set) r->dofs[k] = dofs_[k];
  }
  r->times.eyes_us = Us(t0, Clock::now());
  r->times.total_us += r->times.eyes_us;
}

FrameRecord Pipeline::ProcessMarkers(const Eigen::Matrix3Xd& world_mm, const std::vector<bool>& found, double time_s) {
  const auto t0 = Clock::now();
  const int n = tracker_.marker_template().size();
  if (world_mm.cols() != n || static_cast<int>(found.size()) != n) {
    throw InputError("ProcessMarkers: " + std::to_string(world_mm.cols()) + " positions and " +
                     std::to_string(found.size()) + " flags given for " + std::to_string(n) + " markers");
  }
  if (!std::isfinite(time_s)) throw InputError("ProcessMarkers: the frame time is not finite");
  FrameRecord r;
  r.sequence = marker_frames_++;
  r.time_s = time_s;
  const double dt = StepTime(time_s);
  std::vector<bool> ok(found);
  r.tracking = true;
  r.world_mm = world_mm;
  r.lost.assign(static_cast<size_t>(n), false);
  for (int i = 0; i < n; ++i) {
    ok[i] = found[i] && world_mm.col(i).allFinite();
    r.lost[i] = !ok[i];
    if (!ok[i]) r.world_mm.col(i).setConstant(std::nan(""));
  }
  r.reprojection_px.assign(static_cast<size_t>(n), 0.0);
  r.dofs = dofs_;
  r.status = "3-D markers given";
  r.head_mm = Eigen::Matrix3Xd::Constant(3, n, std::nan(""));
  SolveMarkers(ok, dt, t0, t0, &r);
  return r;
}

void Pipeline::SolveMarkers(const std::vector<bool>& found, double dt, Clock::time_point t0, Clock::time_point t1,
                            FrameRecord* rec) {
  FrameRecord& r = *rec;
  const int n = static_cast<int>(found.size());
  if (!neutral_.valid) {
    CollectNeutral(r.world_mm, found, &r);
    r.neutral_ready = neutral_.valid;
    r.outcome = r.neutral_ready ? FrameOutcome::kSolved : FrameOutcome::kNeutralCapture;
    if (r.neutral_ready) {
      // The frame that completes the neutral shows the neutral face: its DOFs and estimate are
      // those of rest (not an empty row in expression.csv).
      r.dofs = dofs_;
      r.expression = expression_->Estimate(dofs_);
    }
    r.times.total_us = Us(t0, Clock::now());
    return;
  }
  r.neutral_ready = true;
  Eigen::Isometry3d head_from_world;
  if (!HeadFromWorld(r.world_mm, found, dt, &head_from_world)) {
    r.outcome = FrameOutcome::kHeadFrameLost;
    r.head_from_world = last_head_from_world_;  // held, as the DOFs are
    r.status += "; head frame lost (fewer than 3 anchors seen): DOFs held";
    // The filters see no sample while the head frame is lost; when it returns, their next step
    // spans the whole gap, not the one frame since the last call.
    filter_gap_s_ += dt;
    // The face shown is the held one: so is its expression.
    r.expression = expression_->Estimate(dofs_);
    r.times.total_us = Us(t0, Clock::now());
    return;
  }
  const auto t2 = Clock::now();
  r.times.head_us = Us(t1, t2);
  // The temporal filter runs in the head frame, where only the expression moves the markers:
  // filtering world positions would make them lag every head movement. Lost markers enter as
  // NaN (their filters restart) and keep their last position.
  Eigen::Matrix3Xd raw = head_from_world * r.world_mm;
  for (int i = 0; i < n; ++i) {
    if (!found[i]) raw.col(i).setConstant(std::nan(""));
  }
  const double gap_s = filter_gap_s_;
  r.head_mm = filter_.Filter(raw, dt + gap_s);
  filter_gap_s_ = 0.0;
  for (int i = 0; i < n; ++i) {
    if (!found[i]) r.head_mm.col(i) = last_head_.cols() == n ? last_head_.col(i) : neutral_.in_head.col(i);
  }
  last_head_ = r.head_mm;
  r.head_from_world = head_from_world;
  if (options_.filter_head_pose) {
    const Eigen::Matrix3Xd carried = pose_filter_.Filter(head_from_world.inverse() * neutral_.in_head, dt + gap_s);
    const RigidFit pose = FitRigid(carried, neutral_.in_head);
    if (pose.valid) r.head_from_world = pose.target_from_source;
  }
  last_head_from_world_ = r.head_from_world;
  r.world_mm = r.head_from_world.inverse() * r.head_mm;
  const auto t3 = Clock::now();
  r.times.filter_us = Us(t2, t3);
  const Eigen::Matrix3Xd goals = map_.Evaluate(r.head_mm);
  const auto t4 = Clock::now();
  r.times.rbf_us = Us(t3, t4);
  r.ik = ik_.Solve(goals, found, dofs_, options_.ik, &dofs_);
  r.outcome = FrameOutcome::kSolved;
  r.goals = goals;
  r.dofs = dofs_;
  const auto t5 = Clock::now();
  r.times.ik_us = Us(t4, t5);
  r.expression = expression_->Estimate(dofs_);
  const auto t6 = Clock::now();
  r.times.expression_us = Us(t5, t6);
  r.times.total_us = Us(t0, t6);
}

}  // namespace facecap
