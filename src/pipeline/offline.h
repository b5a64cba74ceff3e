// Offline processing of a recorded session or any finite source (`facecap-cli process`,
// `facecap-cli demo`): runs the
// pipeline over every frame, writes markers, DOFs, the muscle-parameter script and the expression
// curves, and — where the session has ground truth (synthetic sessions) — measures the result
// against it.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "pipeline/pipeline.h"
#include "util/json_util.h"

namespace facecap {

struct ProcessOptions {
  std::string face = "default";
  std::filesystem::path calibration;      // default: the session's own
  std::filesystem::path marker_template;  // default: TemplateForFace(face)
  std::filesystem::path predicate;        // default: ColourPredicate::DefaultBlue()
  PipelineOptions pipeline;
  std::function<void(std::size_t done, std::size_t total)> progress;
  // Called with each solved frame's time and full DOF vector (e.g. to stream it over OSC).
  std::function<void(double time_s, const Eigen::VectorXd& dofs, const Eigen::Isometry3d& world_from_head)> on_dofs;
  // The performer (ik/performer.h): a file from `calibrate-performer`, or else, with `calibrate`,
  // fitted from this session itself in a first pass over it (written to OUT/performer.json).
  std::filesystem::path performer_file;
  bool calibrate = true;
  PerformerFitOptions performer_fit;
  // Two videos (ProcessSource): the right one started this many ms after the left
  // (VideoFileSource), or, with `estimate_offset`, estimated from the markers' motion
  // (pipeline/camera_offset.h) within `max_offset_s`.
  double right_offset_ms = 0.0;
  bool estimate_offset = false;
  double max_offset_s = 5.0;
};

// NOLINTNEXTLINE(bugprone-exception-escape): nlohmann::json's destructor, seen as able to throw.
struct ProcessSummary {
  std::size_t frames = 0;
  std::size_t corrupt_frames = 0;
  double tracked_fraction = 0.0;  // markers × frames found / markers × frames
  double fps = 0.0;               // processing speed (frames per second of wall time)
  double ik_residual_mm_median = 0.0;
  bool has_truth = false;
  // tracked_fraction over the marker-frames the truth says can be found (at least half of the
  // sticker seen in both views: a hand over it, or the head turned away, hides the others);
  // −1 when the session's truth has no visibility columns.
  double findable_tracked_fraction = -1.0;
  double marker_rmse_mm = 0.0;      // tracked 3-D markers against the true ones (world)
  double raw_marker_rmse_mm = 0.0;  // the same before the temporal filter (triangulated)
  // Per marker (template order): name, filtered and raw RMS error (mm), fraction of frames found.
  struct MarkerError {
    std::string name;
    double rmse_mm = 0.0, raw_rmse_mm = 0.0, found = 0.0;
  };
  std::vector<MarkerError> markers;
  // RMS deviation of the filtered head-frame markers from their mean over every still stretch
  // of the truth (DOFs unchanged ≥ 0.5 s after the neutral: rests and held apexes), from 0.25 s
  // into each stretch.
  double static_jitter_mm = -1.0;    // −1 when the take has no still stretch (JSON: "none")
  double neutral_jitter_mm = 0.0;    // the same over the neutral capture, before any filter
  double dof_rmse = 0.0;             // solved against true DOFs (muscles and jaw, after neutral)
  double mesh_rmse_mm = 0.0;         // every vertex of the solved face against the true face
  double expression_accuracy = 0.0;  // apex frames classified as their preset
  int apex_frames = 0;
  // Marker-frames where a tracked marker lies on another marker's true position (within 5 mm
  // of it and nearer to it than to its own): the tracker swapped two labels.
  long label_swaps = 0;
  // The solved face's marker motion (the face's own markers at the solved DOFs, without the
  // performer's correction, less their neutral; mm) against the performer's true marker motion
  // in its head frame: how the avatar performs what the performer did, whether or not the
  // performer's face is the solver's.
  double solved_marker_rmse_mm = 0.0;
  // The filtered head pose (head_pose.csv) against the truth's, after the fixed transform
  // between the two head frames (fitted over the take): RMS angle (degrees) and RMS distance of
  // the head frame's origin (mm); −1 without pose truth.
  double head_rotation_deg = -1.0, head_position_mm = -1.0;
  // The solved gaze against the true one (the angle between them, degrees) over the solved
  // frames, for a face with eyes: median, p95 and the fraction of frames whose pupils were
  // measured (docs/method.md "Gaze from the images"); −1 without eyes or truth.
  double gaze_error_deg_median = -1.0, gaze_error_deg_p95 = -1.0, gaze_measured_fraction = -1.0;
  // Blinks, for a face with eyelids whose truth blinks: a blink is a run of solved frames whose
  // lids (the mean of the blink DOFs) are more than half closed; a solved blink matches a true
  // one whose first such frame is at most one frame from its own. F1 over the take; -1 without.
  int true_blinks = 0, solved_blinks = 0, matched_blinks = 0;
  double blink_f1 = -1.0;
  double blink_closure_rmse = -1.0;  // the blink DOFs against the truth over the solved frames
  PinnedReport pinned;               // frames with a DOF on a bound other than its rest value
  // The performer model: {"from": "fitted from the session" | FILE | "none", …} (as import's).
  Json performer;
  // Two videos: the offset used between them (ms) and, when estimated, how.
  double camera_offset_ms = 0.0;
  Json camera_offset;  // null unless estimated
  Json ToJson() const;
};

// The RMS error of solved head poses against true ones, each pair (solved, true) a
// world_from_head. The two head frames differ by a fixed transform X (solved = true · X): its
// rotation is the chordal mean of R_trueᵀ R_solved over the pairs, its translation the mean of
// the solved origin in the true head frame. Gives the RMS angle (degrees) and origin distance
// (mm); leaves them as they are with fewer than two pairs.
void HeadPoseError(const std::vector<std::pair<Eigen::Isometry3d, Eigen::Isometry3d>>& solved_true,
                   double* rotation_deg, double* position_mm);

ProcessSummary ProcessSession(const std::filesystem::path& session_dir, const std::filesystem::path& out_dir,
                              const ProcessOptions& options);

// Any source the GUI opens that ends (capture/source_factory.h): `videos:L,R`, `images:L,R`,
// `session:DIR` or a session folder. Sources other than sessions need `options.calibration`; a
// live source (v4l2, dc1394) is refused (record it first). The source is read once per pass
// (twice when the performer is fitted from it). `notices` (may be null) gets what the source
// reported: files of different lengths, frames skipped.
ProcessSummary ProcessSource(const std::string& source, const std::filesystem::path& out_dir,
                             const ProcessOptions& options, std::vector<std::string>* notices = nullptr);

}  // namespace facecap
