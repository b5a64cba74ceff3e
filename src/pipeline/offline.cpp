#include "pipeline/offline.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "capture/session_reader.h"
#include "capture/source_factory.h"
#include "muscle/deformer.h"
#include "muscle/performance.h"
#include "pipeline/camera_offset.h"
#include "pipeline/performance_writer.h"
#include "util/csv.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/stats.h"

namespace facecap {
namespace {

// Ground truth of a synthetic session: per frame, the true world markers and DOFs.
struct Truth {
  std::map<long, Eigen::Matrix3Xd> world;  // frame → 3 × markers
  std::map<long, Eigen::Matrix3Xd> head;   // frame → 3 × markers in the performer's head frame (mm)
  std::map<long, Eigen::VectorXd> dofs;    // frame → DOFs in the face's order
  // frame → per marker: at least half of the sticker seen in both views (neither view's state
  // "hidden" or "outside"); empty for sessions written without the state columns.
  std::map<long, std::vector<bool>> findable;
  std::map<long, Eigen::Isometry3d> world_from_head;  // head_pose_truth.csv, when present
};

bool LoadTruth(const std::filesystem::path& dir, const FaceModel& face, Truth* truth) {
  const auto markers_path = dir / "ground_truth.csv";
  const auto dofs_path = dir / "dofs_truth.csv";
  if (!std::filesystem::exists(markers_path) || !std::filesystem::exists(dofs_path)) return false;
  const int n = static_cast<int>(face.rig.markers.size());
  const CsvTable m = ReadCsvTable(markers_path);
  const int c_frame = m.RequireColumn("frame"), c_marker = m.RequireColumn("marker");
  const int c_x = m.RequireColumn("world_x"), c_y = m.RequireColumn("world_y"), c_z = m.RequireColumn("world_z");
  const int c_hx = m.Column("head_x"), c_hy = m.Column("head_y"), c_hz = m.Column("head_z");
  const int c_ls = m.Column("left_state"), c_rs = m.Column("right_state");
  const bool head = c_hx >= 0 && c_hy >= 0 && c_hz >= 0, states = c_ls >= 0 && c_rs >= 0;
  for (size_t r = 0; r < m.rows.size(); ++r) {
    const long frame = std::lround(m.Number(r, c_frame));
    const double marker_number = m.Number(r, c_marker);
    if (!(marker_number >= 0 && marker_number < n && marker_number == std::floor(marker_number))) {
      throw InputError(markers_path.string() + ":" + std::to_string(m.lines[r]) + ": marker " +
                       m.rows[r][static_cast<size_t>(c_marker)] + " is not one of the face's " + std::to_string(n));
    }
    const int marker = static_cast<int>(marker_number);
    auto& w = truth->world[frame];
    if (w.cols() != n) w = Eigen::Matrix3Xd::Constant(3, n, std::nan(""));
    w.col(marker) = Eigen::Vector3d(m.Number(r, c_x), m.Number(r, c_y), m.Number(r, c_z));
    if (head) {
      auto& h = truth->head[frame];
      if (h.cols() != n) h = Eigen::Matrix3Xd::Constant(3, n, std::nan(""));
      h.col(marker) = Eigen::Vector3d(m.Number(r, c_hx), m.Number(r, c_hy), m.Number(r, c_hz));
    }
    if (states) {
      auto& v = truth->findable[frame];
      v.resize(static_cast<size_t>(n), false);
      const auto seen = [](const std::string& state) { return state == "visible" || state == "partial"; };
      v[static_cast<size_t>(marker)] =
          seen(m.rows[r][static_cast<size_t>(c_ls)]) && seen(m.rows[r][static_cast<size_t>(c_rs)]);
    }
  }
  const Performance d = LoadDofsCsv(dofs_path, face, /*ignore_unknown_dofs=*/true);
  if (d.frames.size() != d.times.size()) throw InputError(dofs_path.string() + ": no 'frame' column");
  for (size_t i = 0; i < d.frames.size(); ++i) truth->dofs[d.frames[i]] = d.dofs[i];
  const auto pose_path = dir / "head_pose_truth.csv";
  if (std::filesystem::exists(pose_path)) {
    const PoseTable p = ReadPoseTable(pose_path);
    for (size_t r = 0; r < p.poses.size(); ++r) truth->world_from_head[p.frames[r]] = p.poses[r];
  }
  return true;
}

// The frames of one offline take, read once per pass: a recorded session, or any source the
// GUI opens (two videos, two image folders, …) re-opened for each pass.
class FrameFeed {
 public:
  virtual ~FrameFeed() = default;
  virtual std::size_t size() const = 0;  // frames expected (for the progress bar)
  virtual void Rewind() = 0;
  // The next frame (false at the end); `skipped` counts the unreadable ones passed over.
  virtual bool Next(StereoFrame* frame, std::size_t* skipped) = 0;
};

class SessionFeed final : public FrameFeed {
 public:
  explicit SessionFeed(const SessionReader* reader) : reader_(reader) {}
  std::size_t size() const override { return reader_->size(); }
  void Rewind() override { next_ = 0; }
  bool Next(StereoFrame* frame, std::size_t* skipped) override {
    std::string problem;
    while (next_ < reader_->size()) {
      if (reader_->ReadInto(next_++, *frame, &problem)) return true;
      ++*skipped;
    }
    return false;
  }

 private:
  const SessionReader* reader_;
  std::size_t next_ = 0;
};

class SourceFeed final : public FrameFeed {
 public:
  explicit SourceFeed(SourceSpec spec) : spec_(std::move(spec)) { Rewind(); }
  ~SourceFeed() override {
    if (source_) source_->Stop();
  }
  std::size_t size() const override { return info_.frame_count > 0 ? static_cast<std::size_t>(info_.frame_count) : 0; }
  const SourceInfo& info() const { return info_; }
  void Rewind() override {
    if (source_) source_->Stop();
    source_ = OpenStereoSource(spec_);
    source_->Start();
    notices_.clear();
    // The first frame read now: an image folder knows its size only from its first image.
    pending_.reset();
    StereoFrame first;
    std::size_t skipped = 0;
    if (Read(&first, &skipped)) pending_ = std::move(first);
    info_ = source_->Info();
    if (pending_ && info_.width == 0) {
      info_.width = pending_->left.image.width;
      info_.height = pending_->left.image.height;
    }
  }
  bool Next(StereoFrame* frame, std::size_t* skipped) override {
    if (pending_) {
      *frame = std::move(*pending_);
      pending_.reset();
      return true;
    }
    return Read(frame, skipped);
  }
  const std::vector<std::string>& notices() const { return notices_; }

 private:
  bool Read(StereoFrame* frame, std::size_t* skipped) {
    while (!source_->AtEnd()) {
      std::optional<StereoFrame> f = source_->Next(std::chrono::milliseconds(5000));
      for (std::string& n : source_->TakeNotices()) notices_.push_back(std::move(n));
      if (f) {
        *frame = std::move(*f);
        return true;
      }
    }
    *skipped = source_->Stats().skipped_corrupt;
    return false;
  }

  SourceSpec spec_;
  std::optional<StereoFrame> pending_;
  std::unique_ptr<StereoSource> source_;
  SourceInfo info_;
  std::vector<std::string> notices_;
};

// What ProcessFrames needs to know of the take besides its frames.
struct TakeInfo {
  std::string name;                   // for messages
  std::filesystem::path calibration;  // resolved
  int width = 0, height = 0;
  double fps = 30.0;
  std::filesystem::path truth_dir;  // a synthetic session's folder, or empty
};

}  // namespace

void HeadPoseError(const std::vector<std::pair<Eigen::Isometry3d, Eigen::Isometry3d>>& solved_true,
                   double* rotation_deg, double* position_mm) {
  if (solved_true.size() < 2) return;
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  for (const auto& [solved, truth] : solved_true) {
    sum += truth.linear().transpose() * solved.linear();
    origin += truth.inverse() * solved.translation();
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d x = svd.matrixU() * svd.matrixV().transpose();
  if (x.determinant() < 0.0) {
    Eigen::Matrix3d flip = Eigen::Matrix3d::Identity();
    flip(2, 2) = -1.0;
    x = svd.matrixU() * flip * svd.matrixV().transpose();
  }
  origin /= static_cast<double>(solved_true.size());
  double angle_se = 0.0, position_se = 0.0;
  for (const auto& [solved, truth] : solved_true) {
    const Eigen::AngleAxisd off(Eigen::Matrix3d(truth.linear() * x * solved.linear().transpose()));
    angle_se += off.angle() * off.angle();
    position_se += (solved.translation() - truth * origin).squaredNorm();
  }
  const double n = static_cast<double>(solved_true.size());
  *rotation_deg = std::sqrt(angle_se / n) * 180.0 / M_PI;
  *position_mm = std::sqrt(position_se / n);
}

Json ProcessSummary::ToJson() const {
  Json j = {{"frames", frames},
            {"corrupt_frames", corrupt_frames},
            {"tracked_fraction", tracked_fraction},
            {"fps", fps},
            {"ik_residual_mm_median", ik_residual_mm_median},
            {"pinned_fraction", pinned.fraction},
            {"performer", performer}};
  if (camera_offset_ms != 0.0) j["camera_offset_ms"] = camera_offset_ms;
  if (!camera_offset.is_null()) j["camera_offset"] = camera_offset;
  if (has_truth) {
    if (findable_tracked_fraction >= 0.0) j["findable_tracked_fraction"] = findable_tracked_fraction;
    j["marker_rmse_mm"] = marker_rmse_mm;
    j["raw_marker_rmse_mm"] = raw_marker_rmse_mm;
    if (static_jitter_mm >= 0.0) {
      j["static_jitter_mm"] = static_jitter_mm;
    } else {
      j["static_jitter_mm"] = "none";  // no still stretch in the take to measure it over
    }
    j["neutral_jitter_mm"] = neutral_jitter_mm;
    j["dof_rmse"] = dof_rmse;
    j["mesh_rmse_mm"] = mesh_rmse_mm;
    j["expression_accuracy"] = expression_accuracy;
    j["apex_frames"] = apex_frames;
    j["label_swaps"] = label_swaps;
    j["solved_marker_rmse_mm"] = solved_marker_rmse_mm;
    if (blink_closure_rmse >= 0.0) {
      j["blinks"] = {{"true", true_blinks},
                     {"solved", solved_blinks},
                     {"matched", matched_blinks},
                     {"closure_rmse", blink_closure_rmse}};
      if (blink_f1 >= 0.0) j["blinks"]["f1"] = blink_f1;
    }
    if (gaze_error_deg_median >= 0.0) {
      j["gaze_error_deg"] = {{"median", gaze_error_deg_median},
                             {"p95", gaze_error_deg_p95},
                             {"measured_fraction", gaze_measured_fraction}};
    }
    if (head_rotation_deg >= 0.0) {
      j["head_rotation_deg"] = head_rotation_deg;
      j["head_position_mm"] = head_position_mm;
    }
    Json per = Json::object();
    for (const MarkerError& m : markers) {
      per[m.name] = {{"rmse_mm", m.rmse_mm}, {"raw_rmse_mm", m.raw_rmse_mm}, {"found", m.found}};
    }
    j["markers"] = per;
  }
  return j;
}

namespace {

// The rig's calibration, refused when made for images of another size than the take's.
StereoRig LoadRigFor(const TakeInfo& take) {
  const std::filesystem::path& calib = take.calibration;
  StereoRig rig = StereoRig::Load(calib);
  if (rig.left.width != take.width || rig.left.height != take.height) {
    throw InputError(calib.string() + ": calibrated for " + std::to_string(rig.left.width) + "x" +
                     std::to_string(rig.left.height) + " images but " + take.name + " has " +
                     std::to_string(take.width) + "x" + std::to_string(take.height) +
                     " (a calibration from another rig?)");
  }
  return rig;
}

// What a pipeline over the take is made of (each owned by ProcessFrames).
struct Setup {
  const LoadedFace& loaded;
  const StereoRig& rig;
  const ColourPredicate& predicate;
  const MarkerTemplate& templ;
  const PipelineOptions& po;
};

// The performer model the take is solved with, and where it came from (for the summary).
struct ChosenPerformer {
  PerformerModel model;
  std::string from = "none";
};

// The first pass over the take: the goals of every frame `first` tracks, for fitting the performer.
TakeGoals CollectGoals(FrameFeed& feed, Pipeline& first, const ProcessOptions& options) {
  TakeGoals goals;
  StereoFrame frame;
  std::size_t skipped = 0, i = 0;
  feed.Rewind();
  while (feed.Next(&frame, &skipped)) {
    ++i;
    const FrameRecord r = first.Process(frame);
    if (options.progress && feed.size() > 0) options.progress(std::min(i, feed.size()), 2 * feed.size());
    if (r.goals.cols() == 0) continue;
    goals.goals.push_back(r.goals);
    goals.valid.push_back(r.Found());
  }
  return goals;
}

// The performer: a file, or fitted from a first pass over the session (its tracked goals). A
// session that cannot calibrate (too short, a marker never found) is processed without one and
// the summary says why: the user's take is processed either way.
ChosenPerformer ChoosePerformer(FrameFeed& feed, const TakeInfo& take, const ProcessOptions& options,
                                const Setup& setup, const Pipeline& pipeline) {
  ChosenPerformer performer;
  if (!options.performer_file.empty()) {
    performer.model = PerformerModel::Load(options.performer_file);
    performer.model.CheckFor(setup.loaded.face, pipeline.ik_solver().bindings(), options.performer_file.string());
    performer.from = options.performer_file.string();
  } else if (options.calibrate) {
    Pipeline first(&setup.loaded, setup.rig, setup.predicate, setup.templ, setup.po);
    const TakeGoals goals = CollectGoals(feed, first, options);
    try {
      PerformerFitOptions fit = options.performer_fit;
      if (fit.presets == nullptr) fit.presets = &setup.loaded.presets;
      performer.model = FitPerformer(first.ik_solver(), goals, setup.po.ik, fit, take.name);
      performer.from = "fitted from the session";
    } catch (const InputError& e) {
      performer.from = std::string("none (not calibrated: ") + e.what() + ")";
    }
  }
  return performer;
}

void CreateOutputFolder(const std::filesystem::path& out_dir) {
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) throw InputError(out_dir.string() + ": cannot create the output folder (" + ec.message() + ")");
}

// The face's own markers (the forward model alone, not the performer's correction): the avatar.
Eigen::Matrix3Xd FaceMarkers(const FaceModel& face, const FaceDeformer& deformer, const Eigen::VectorXd& dofs) {
  Eigen::Matrix3Xd out(3, static_cast<Eigen::Index>(face.rig.markers.size()));
  for (std::size_t j = 0; j < face.rig.markers.size(); ++j) {
    out.col(static_cast<Eigen::Index>(j)) = deformer.DeformVertex(dofs, face.rig.markers[j].vertex);
  }
  return out;
}

// What the frames of the take are scored with: the face, its pipeline, the truth (if any).
struct ScoreContext {
  const LoadedFace& loaded;
  const Pipeline& pipeline;
  const MarkerTemplate& templ;
  const Truth& truth;
  bool has_truth;
  std::vector<Dof> dof_info;
  Eigen::Matrix3Xd solver_neutral;  // FaceMarkers at the face's neutral DOFs
  int n;                            // markers
  double fps;
};

// The running counts and sums over the frames of the take that the summary is made of.
struct Scores {
  explicit Scores(int n)
      : own_se(static_cast<size_t>(n), 0.0),
        own_raw_se(static_cast<size_t>(n), 0.0),
        own_n(static_cast<size_t>(n), 0),
        own_found(static_cast<size_t>(n), 0) {}

  std::size_t frames = 0;
  std::vector<Eigen::VectorXd> solved_dofs;
  double solved_se = 0.0;
  long solved_n = 0;
  double marker_se = 0.0, raw_se = 0.0, dof_se = 0.0, mesh_se = 0.0;
  long marker_n = 0, dof_n = 0, mesh_n = 0, found_total = 0, findable_n = 0, findable_found = 0;
  std::vector<double> own_se, own_raw_se;
  std::vector<long> own_n, own_found;
  std::vector<Eigen::Matrix3Xd> neutral_head;
  Eigen::Matrix3Xd p_true, p_solved;
  int apex_frames = 0, apex_correct = 0;
  std::vector<double> gaze_errors_deg;  // solved frames of a face with eyes
  long gaze_measured = 0;
  // Solved frames of a face with eyelids: frame, the true and the solved mean blink DOF.
  std::vector<std::array<double, 3>> lids;
  long label_swaps = 0;
  std::vector<std::pair<Eigen::Isometry3d, Eigen::Isometry3d>> head_poses;  // solved, true
  // Still stretches (truth DOFs unchanged for ≥ 0.5 s after the neutral): the filtered
  // head-frame markers, from 0.25 s into the stretch on (the filter settles after a movement).
  std::vector<Eigen::Matrix3Xd> still;
  std::vector<std::vector<bool>> still_found;
  Eigen::VectorXd still_dofs;
  int still_age = 0;
  double still_se = 0.0;
  long still_n = 0;
};

// Ends the current still stretch, adding its markers' spread to the static jitter when it is long enough.
void CloseStretch(int n, double fps, Scores* sc) {
  if (static_cast<double>(sc->still.size()) >= 0.25 * fps) {
    for (int j = 0; j < n; ++j) {
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      int k = 0;
      for (size_t t = 0; t < sc->still.size(); ++t) {
        if (sc->still_found[t][j]) mean += sc->still[t].col(j), ++k;
      }
      if (k < 2) continue;
      mean /= k;
      for (size_t t = 0; t < sc->still.size(); ++t) {
        if (sc->still_found[t][j]) sc->still_se += (sc->still[t].col(j) - mean).squaredNorm(), ++sc->still_n;
      }
    }
  }
  sc->still.clear();
  sc->still_found.clear();
}

// Counts the frame's found markers: of all, and of those the truth says can be found.
void CountFound(const FrameRecord& r, long f, const ScoreContext& ctx, Scores* sc) {
  const auto fv = ctx.truth.findable.find(f);
  for (int j = 0; j < ctx.n; ++j) {
    const bool found = r.tracking && !r.lost[j];
    sc->found_total += found;
    sc->own_found[j] += found;
    if (fv != ctx.truth.findable.end() && fv->second[static_cast<size_t>(j)]) {
      ++sc->findable_n;
      sc->findable_found += found;
    }
  }
}

// The frame's tracked markers (filtered and raw) against the true world markers.
void ScoreMarkers(const FrameRecord& r, const Eigen::Matrix3Xd& true_world, int n, Scores* sc) {
  for (int j = 0; j < n; ++j) {
    if (r.lost[j] || !true_world.col(j).allFinite()) continue;
    const double own = (r.world_mm.col(j) - true_world.col(j)).squaredNorm();
    const double raw = (r.tracking_result.world.col(j) - true_world.col(j)).squaredNorm();
    sc->marker_se += own;
    sc->raw_se += raw;
    ++sc->marker_n;
    sc->own_se[j] += own;
    sc->own_raw_se[j] += raw;
    ++sc->own_n[j];
    // A label swap: the marker reported as j sits on another marker's true position.
    for (int k = 0; k < n; ++k) {
      if (k != j && true_world.col(k).allFinite() &&
          (r.world_mm.col(j) - true_world.col(k)).squaredNorm() < std::min(own, 25.0)) {
        ++sc->label_swaps;
        break;
      }
    }
  }
}

// Extends the current still stretch with the frame when its true DOFs are the stretch's, else
// closes it and starts the next.
void TrackStillStretch(const FrameRecord& r, const Eigen::VectorXd& true_dofs, const ScoreContext& ctx, Scores* sc) {
  if (sc->still_dofs.size() == true_dofs.size() && (true_dofs - sc->still_dofs).cwiseAbs().maxCoeff() < 1e-12) {
    if (++sc->still_age > 0.25 * ctx.fps && r.head_mm.allFinite()) {
      sc->still.push_back(r.head_mm);
      std::vector<bool> found(static_cast<size_t>(ctx.n));
      for (int j = 0; j < ctx.n; ++j) found[j] = !r.lost[j];
      sc->still_found.push_back(found);
    }
  } else {
    CloseStretch(ctx.n, ctx.fps, sc);
    sc->still_dofs = true_dofs;
    sc->still_age = 0;
  }
}

// A solved frame against its true DOFs: the still stretches, the DOF, solved-marker and mesh
// errors, and the apex frames' expressions.
void ScoreSolved(const FrameRecord& r, long f, const Eigen::VectorXd& true_dofs, const ScoreContext& ctx, Scores* sc) {
  const FaceModel& face = ctx.loaded.face;
  const ExpressionPresets& presets = ctx.loaded.presets;
  TrackStillStretch(r, true_dofs, ctx, sc);
  for (int k = 0; k <= face.JawDof(); ++k) {
    sc->dof_se += std::pow((r.dofs[k] - true_dofs[k]) / std::max(ctx.dof_info[k].max - ctx.dof_info[k].min, 1e-12), 2);
    ++sc->dof_n;
  }
  if (face.HasGaze()) {
    const Eigen::Vector3d solved = GazeRotation(face, r.dofs) * Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d truth = GazeRotation(face, true_dofs) * Eigen::Vector3d::UnitZ();
    sc->gaze_errors_deg.push_back(std::acos(std::clamp(solved.dot(truth), -1.0, 1.0)) * 180.0 / std::numbers::pi);
    sc->gaze_measured += r.gaze.valid;
  }
  if (face.HasLids()) {
    double truth = 0.0, solved = 0.0;
    int count = 0;
    for (int e = 0; e < static_cast<int>(face.rig.eyes.size()); ++e) {
      const int k = face.LidDof(e);
      if (k < 0) continue;
      truth += true_dofs[k];
      solved += r.dofs[k];
      ++count;
    }
    sc->lids.push_back({static_cast<double>(f), truth / count, solved / count});
  }
  // The solved face's marker motion against the performer's true marker motion.
  const auto th = ctx.truth.head.find(f), th0 = ctx.truth.head.begin();
  if (th != ctx.truth.head.end()) {
    const Eigen::Matrix3Xd solved = FaceMarkers(face, ctx.pipeline.deformer(), r.dofs);
    for (int j = 0; j < ctx.n; ++j) {
      const Eigen::Vector3d performed = th->second.col(j) - th0->second.col(j);
      const Eigen::Vector3d made = (solved.col(j) - ctx.solver_neutral.col(j)) * face.mm_per_unit;
      if (performed.allFinite()) sc->solved_se += (made - performed).squaredNorm(), ++sc->solved_n;
    }
  }
  ctx.pipeline.deformer().Deform(true_dofs, &sc->p_true);
  ctx.pipeline.deformer().Deform(r.dofs, &sc->p_solved);
  sc->mesh_se += (sc->p_true - sc->p_solved).colwise().squaredNorm().sum();
  sc->mesh_n += sc->p_true.cols();
  // Apex frames: the truth's muscles and jaw sit exactly on a preset other than neutral (the eyes
  // look about and blink as they will: no preset holds them).
  const Eigen::Index expression_dofs = face.JawDof() + 1;
  for (size_t p = 0; p < presets.names.size(); ++p) {
    if (presets.names[p] == "neutral") continue;
    if ((true_dofs.head(expression_dofs) - presets.dofs[p].head(expression_dofs)).cwiseAbs().maxCoeff() < 1e-9) {
      ++sc->apex_frames;
      sc->apex_correct += r.expression.nearest == static_cast<int>(p);
    }
  }
}

// A tracked frame against the truth: its markers, its head pose and, once solved, its DOFs.
void ScoreAgainstTruth(const FrameRecord& r, long f, const ScoreContext& ctx, Scores* sc) {
  const auto tw = ctx.truth.world.find(f);
  if (tw != ctx.truth.world.end()) ScoreMarkers(r, tw->second, ctx.n, sc);
  const auto tp = ctx.truth.world_from_head.find(f);
  if (r.neutral_ready && tp != ctx.truth.world_from_head.end()) {
    sc->head_poses.emplace_back(r.head_from_world.inverse(), tp->second);
  }
  const auto td = ctx.truth.dofs.find(f);
  if (r.neutral_ready && td != ctx.truth.dofs.end()) ScoreSolved(r, f, td->second, ctx, sc);
}

// The pass that makes the outputs: every frame of the feed through `pipeline`, into `writer` and
// the scores. Gives the number of unreadable frames skipped.
std::size_t RunPass(FrameFeed& feed, Pipeline& pipeline, const ProcessOptions& options, const ScoreContext& ctx,
                    PerformanceWriter* writer, Scores* sc) {
  // After a first pass (the performer fitted from the take), the progress goes on from its end.
  const bool two_passes = options.performer_file.empty() && options.calibrate;
  const std::size_t progress_done = two_passes ? feed.size() : 0, progress_total = (two_passes ? 2 : 1) * feed.size();
  StereoFrame frame;
  std::size_t skipped = 0, i = 0;
  feed.Rewind();
  while (feed.Next(&frame, &skipped)) {
    const FrameRecord r = pipeline.Process(frame);
    ++sc->frames;
    const long f = static_cast<long>(frame.sequence);
    CountFound(r, f, ctx, sc);
    writer->Add(f, r);
    if (r.neutral_ready) sc->solved_dofs.push_back(r.dofs);
    if (r.neutral_ready && options.on_dofs) options.on_dofs(r.time_s, r.dofs, r.head_from_world.inverse());
    if (!r.neutral_ready && r.tracking && r.head_mm.allFinite()) sc->neutral_head.push_back(r.head_mm);
    if (ctx.has_truth && r.tracking) ScoreAgainstTruth(r, f, ctx, sc);
    ++i;
    if (options.progress && feed.size() > 0) options.progress(progress_done + std::min(i, feed.size()), progress_total);
  }
  return skipped;
}

// The summary's errors against the truth, from the scores.
// Blinks against the truth (ProcessSummary::blink_f1): the first frame of each run of frames more
// than half closed, in the truth and in the solve, matched greedily within one frame.
void ScoreBlinks(const std::vector<std::array<double, 3>>& lids, ProcessSummary* s) {
  if (lids.empty()) return;
  std::vector<double> truth_onsets, solved_onsets;
  bool truth_closed = false, solved_closed = false;
  double se = 0.0;
  for (const auto& [frame, truth, solved] : lids) {
    if (truth > 0.5 && !truth_closed) truth_onsets.push_back(frame);
    if (solved > 0.5 && !solved_closed) solved_onsets.push_back(frame);
    truth_closed = truth > 0.5;
    solved_closed = solved > 0.5;
    se += (solved - truth) * (solved - truth);
  }
  s->blink_closure_rmse = std::sqrt(se / static_cast<double>(lids.size()));
  s->true_blinks = static_cast<int>(truth_onsets.size());
  s->solved_blinks = static_cast<int>(solved_onsets.size());
  if (truth_onsets.empty()) return;  // nothing to score a detector by
  std::vector<bool> used(solved_onsets.size(), false);
  for (double t : truth_onsets) {
    for (size_t k = 0; k < solved_onsets.size(); ++k) {
      if (used[k] || std::abs(solved_onsets[k] - t) > 1.0) continue;
      used[k] = true;
      ++s->matched_blinks;
      break;
    }
  }
  const double precision = s->solved_blinks ? static_cast<double>(s->matched_blinks) / s->solved_blinks : 0.0;
  const double recall = static_cast<double>(s->matched_blinks) / s->true_blinks;
  s->blink_f1 = precision + recall > 0.0 ? 2.0 * precision * recall / (precision + recall) : 0.0;
}

void SummariseTruth(const Scores& sc, const ScoreContext& ctx, ProcessSummary* s) {
  s->findable_tracked_fraction =
      sc.findable_n ? static_cast<double>(sc.findable_found) / static_cast<double>(sc.findable_n) : -1.0;
  s->marker_rmse_mm = sc.marker_n ? std::sqrt(sc.marker_se / sc.marker_n) : 0.0;
  s->raw_marker_rmse_mm = sc.marker_n ? std::sqrt(sc.raw_se / sc.marker_n) : 0.0;
  for (int j = 0; j < ctx.n; ++j) {
    ProcessSummary::MarkerError m;
    m.name = ctx.templ.markers[j].name;
    m.rmse_mm = sc.own_n[j] ? std::sqrt(sc.own_se[j] / sc.own_n[j]) : 0.0;
    m.raw_rmse_mm = sc.own_n[j] ? std::sqrt(sc.own_raw_se[j] / sc.own_n[j]) : 0.0;
    m.found = s->frames ? static_cast<double>(sc.own_found[j]) / static_cast<double>(s->frames) : 0.0;
    s->markers.push_back(m);
  }
  s->dof_rmse = sc.dof_n ? std::sqrt(sc.dof_se / sc.dof_n) : 0.0;
  s->mesh_rmse_mm = sc.mesh_n ? std::sqrt(sc.mesh_se / sc.mesh_n) * ctx.loaded.face.mm_per_unit : 0.0;
  s->expression_accuracy = s->apex_frames ? static_cast<double>(sc.apex_correct) / s->apex_frames : 0.0;
  HeadPoseError(sc.head_poses, &s->head_rotation_deg, &s->head_position_mm);
  if (!sc.gaze_errors_deg.empty()) {
    s->gaze_error_deg_median = Quantile(sc.gaze_errors_deg, 0.5);
    s->gaze_error_deg_p95 = Quantile(sc.gaze_errors_deg, 0.95);
    s->gaze_measured_fraction = static_cast<double>(sc.gaze_measured) / static_cast<double>(sc.gaze_errors_deg.size());
  }
  ScoreBlinks(sc.lids, s);
}

// The summary's figures from the scores of a pass that took `seconds` (its last still stretch
// closed).
void Summarise(const Scores& sc, const ScoreContext& ctx, const std::vector<double>& ik_residuals_mm, double seconds,
               ProcessSummary* s) {
  const int n = ctx.n;
  s->frames = sc.frames;
  s->apex_frames = sc.apex_frames;
  s->label_swaps = sc.label_swaps;
  s->fps = seconds > 0.0 ? s->frames / seconds : 0.0;
  s->tracked_fraction = s->frames ? static_cast<double>(sc.found_total) / (static_cast<double>(s->frames) * n) : 0.0;
  s->ik_residual_mm_median = Quantile(ik_residuals_mm, 0.5);
  s->pinned = CountPinned(ctx.loaded.face, sc.solved_dofs);
  s->solved_marker_rmse_mm = sc.solved_n ? std::sqrt(sc.solved_se / sc.solved_n) : 0.0;
  if (s->has_truth) SummariseTruth(sc, ctx, s);
  if (s->has_truth && sc.still_n > 0) s->static_jitter_mm = std::sqrt(sc.still_se / sc.still_n);
  // Raw jitter: RMS deviation of the (unfiltered) head-frame markers from their mean over the
  // neutral capture.
  if (sc.neutral_head.size() > 2) {
    Eigen::Matrix3Xd mean = Eigen::Matrix3Xd::Zero(3, n);
    for (const auto& m : sc.neutral_head) mean += m;
    mean /= static_cast<double>(sc.neutral_head.size());
    double se = 0.0;
    for (const auto& m : sc.neutral_head) se += (m - mean).colwise().squaredNorm().sum();
    s->neutral_jitter_mm = std::sqrt(se / (static_cast<double>(sc.neutral_head.size()) * n));
  }
}

ProcessSummary ProcessFrames(FrameFeed& feed, const TakeInfo& take, const std::filesystem::path& out_dir,
                             const ProcessOptions& options) {
  const LoadedFace loaded = LoadFace(options.face);
  const FaceModel& face = loaded.face;
  const StereoRig rig = LoadRigFor(take);
  const MarkerTemplate templ =
      options.marker_template.empty() ? TemplateForFace(face) : MarkerTemplate::Load(options.marker_template);
  const ColourPredicate predicate =
      options.predicate.empty() ? ColourPredicate::DefaultBlue() : ColourPredicate::Load(options.predicate);
  PipelineOptions po = options.pipeline;
  po.fps = take.fps;
  Pipeline pipeline(&loaded, rig, predicate, templ, po);
  const ChosenPerformer performer =
      ChoosePerformer(feed, take, options, Setup{loaded, rig, predicate, templ, po}, pipeline);
  pipeline.SetPerformer(performer.model);

  CreateOutputFolder(out_dir);

  const int n = templ.size();
  PerformanceWriter writer(face, templ, po.fps);

  Truth truth;
  ProcessSummary s;
  s.performer = performer.model.SummaryJson(performer.from);
  s.has_truth = !take.truth_dir.empty() && LoadTruth(take.truth_dir, face, &truth);
  const ScoreContext ctx{loaded,
                         pipeline,
                         templ,
                         truth,
                         s.has_truth,
                         face.Dofs(),
                         FaceMarkers(face, pipeline.deformer(), face.NeutralDofs()),
                         n,
                         po.fps};
  Scores scores(n);

  const auto start = std::chrono::steady_clock::now();
  s.corrupt_frames = RunPass(feed, pipeline, options, ctx, &writer, &scores);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  CloseStretch(n, po.fps, &scores);  // the take's last still stretch
  Summarise(scores, ctx, writer.ik_residuals_mm(), seconds, &s);

  writer.Write(out_dir, pipeline);
  if (!performer.model.empty() && options.performer_file.empty())
    performer.model.Save(out_dir / "performer.json", face.mm_per_unit);
  WriteFileAtomic(out_dir / "summary.json", s.ToJson().dump(2) + "\n");
  return s;
}

}  // namespace

ProcessSummary ProcessSession(const std::filesystem::path& session_dir, const std::filesystem::path& out_dir,
                              const ProcessOptions& options) {
  const SessionReader reader(session_dir);
  TakeInfo take;
  take.name = session_dir.string();
  take.calibration = options.calibration;
  if (take.calibration.empty()) {
    if (reader.metadata().calibration.empty()) {
      throw InputError(session_dir.string() + ": the session names no calibration; give --calib FILE");
    }
    take.calibration = session_dir / reader.metadata().calibration;
  }
  take.width = reader.metadata().width;
  take.height = reader.metadata().height;
  take.fps = reader.metadata().fps;
  take.truth_dir = session_dir;
  SessionFeed feed(&reader);
  return ProcessFrames(feed, take, out_dir, options);
}

ProcessSummary ProcessSource(const std::string& source, const std::filesystem::path& out_dir,
                             const ProcessOptions& options, std::vector<std::string>* notices) {
  const bool offset = options.right_offset_ms != 0.0 || options.estimate_offset;
  const SourceSpec spec = std::filesystem::is_directory(source) ? SourceSpec{} : SourceSpec::Parse(source);
  if (offset && (std::filesystem::is_directory(source) || spec.kind != SourceSpec::Kind::kVideos)) {
    throw InputError(source + ": --offset-ms and --estimate-offset apply to two videos (videos:LEFT,RIGHT)");
  }
  if (std::filesystem::is_directory(source)) return ProcessSession(source, out_dir, options);
  if (spec.kind == SourceSpec::Kind::kSession) return ProcessSession(spec.left, out_dir, options);
  if (spec.kind == SourceSpec::Kind::kV4l2 || spec.kind == SourceSpec::Kind::kDc1394) {
    throw InputError(source + ": a live source has no end; record it first (facecap-cli record " + source +
                     " --out SESSION --seconds N), then process the session");
  }
  if (options.calibration.empty()) {
    throw InputError(source + ": give the rig's calibration with --calib FILE (facecap-cli calibrate makes one)");
  }
  SourceSpec opened = spec;
  opened.right_offset_ms = options.right_offset_ms;
  Json offset_json;
  if (options.estimate_offset) {
    const LoadedFace loaded = LoadFace(options.face);
    const CameraOffsetEstimate e = EstimateCameraOffset(
        spec, StereoRig::Load(options.calibration),
        options.predicate.empty() ? ColourPredicate::DefaultBlue() : ColourPredicate::Load(options.predicate),
        options.marker_template.empty() ? TemplateForFace(loaded.face) : MarkerTemplate::Load(options.marker_template),
        options.max_offset_s);
    opened.right_offset_ms = e.offset_ms;
    offset_json = {{"offset_ms", e.offset_ms},
                   {"coarse_ms", e.coarse_ms},
                   {"correlation", e.correlation},
                   {"samples", e.samples},
                   {"epipolar_px_before", e.epipolar_px_before},
                   {"epipolar_px_after", e.epipolar_px_after}};
    if (notices != nullptr) notices->push_back(e.Report());
  }
  SourceFeed feed(opened);
  TakeInfo take;
  take.name = source;
  take.calibration = options.calibration;
  take.width = feed.info().width;
  take.height = feed.info().height;
  take.fps = feed.info().fps > 0.0 ? feed.info().fps : 30.0;
  ProcessSummary s = ProcessFrames(feed, take, out_dir, options);
  s.camera_offset_ms = opened.right_offset_ms;
  s.camera_offset = offset_json;
  if (notices != nullptr) notices->insert(notices->end(), feed.notices().begin(), feed.notices().end());
  if (s.camera_offset_ms != 0.0) WriteFileAtomic(out_dir / "summary.json", s.ToJson().dump(2) + "\n");
  return s;
}

}  // namespace facecap
