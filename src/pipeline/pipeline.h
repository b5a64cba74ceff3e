// The processing pipeline shared by the GUI and the CLI (method.md §5–9):
//   stereo frame → colour predicate → blobs → marker template → triangulation → head frame
//   → temporal filter (in the head frame) → neutral reference → RBF (head frame → face vertices)
//   → IK → DOFs → expression estimate,
// with per-stage timing and a per-frame record. It knows nothing of threads; a worker wraps it.
// ProcessMarkers runs the stages after triangulation alone, for 3-D markers measured elsewhere
// (another motion-capture system, a trajectory file: pipeline/import.h).
//
// The neutral reference is captured automatically from the first `neutral_seconds` of tracked
// frames (the performer holds a neutral face); a capture whose markers move more than
// `neutral_max_spread_mm` is rejected and started again, with a message saying which marker.
#pragma once

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "ik/expression.h"
#include "ik/ik_solver.h"
#include "ik/performer.h"
#include "muscle/face_io.h"
#include "rbf/rbf.h"
#include "tracking/eye_tracker.h"
#include "tracking/marker_tracker.h"
#include "tracking/temporal_filter.h"

namespace facecap {

enum class HeadFrameMode { kRigidFit, kPaper };

struct PipelineOptions {
  TrackerOptions tracker;
  FilterOptions filter;
  HeadFrameMode head_frame = HeadFrameMode::kRigidFit;
  double neutral_seconds = 1.0;  // (at least two frames)
  // Every marker must be seen in this fraction of the capture's frames, and in both halves.
  double neutral_min_seen_fraction = 0.5;
  double neutral_max_spread_mm = 3.0;  // drift between the halves of the capture
  // A marker's RMS spread over the capture may be this many times neutral_max_spread_mm (a
  // sticker's noise, larger along depth, is not the performer moving).
  double neutral_noise_factor = 4.0;
  // With three anchors seen the head frame fits them to where each sat over the last
  // `anchor_reference_s` with four seen (a running mean, s): longer than one frame's noise,
  // shorter than the ~0.5 s in which an expression moves an anchor.
  double anchor_reference_s = 0.1;
  // kRigidFit: an anchor this far (mm) from where the others put it is left out of the head
  // frame for the frame (FitRigidRobust); 0 keeps every anchor.
  double anchor_outlier_mm = 1.5;
  // The head's pose is filtered too (docs/method.md, "Head pose"), and the world markers are the
  // filtered head-frame markers placed by the filtered pose: placed by each frame's own pose,
  // they would carry the anchors' noise as a rotation that the lever arm to the chin multiplies.
  // The pose goes through the markers' filter with the head's own acceleration spectral density
  // (mm²/s³; a head turns and sways faster than the skin moves on it). false places the markers
  // by each frame's own pose. The head-frame markers, and so the face, are the same either way.
  bool filter_head_pose = true;
  double head_pose_process_noise = 1000.0;
  RbfOptions rbf;
  IkOptions ik;
  ExpressionOptions expression;
  // Gaze from the images (tracking/eye_tracker.h) for a face with eyes: each eye's pupil found in
  // both views, calibrated by the neutral capture (the performer looks straight ahead), sets the
  // gaze DOFs; while no pupil is seen (a blink) the gaze is held.
  bool track_gaze = true;
  EyeTrackerOptions eyes;
  double fps = 30.0;  // used when frames carry no timestamps
  PipelineOptions();
  void Validate() const;
};

struct StageTimes {
  double tracking_us = 0.0;  // predicate, blobs, template, triangulation
  double filter_us = 0.0;
  double head_us = 0.0;
  double rbf_us = 0.0;
  double ik_us = 0.0;
  double expression_us = 0.0;
  double eyes_us = 0.0;
  double total_us = 0.0;
};

// What became of a frame; FrameRecord::status says it in words.
enum class FrameOutcome {
  kNotTracking,     // the template is not initialised: the markers are not (yet) found
  kNeutralCapture,  // the neutral reference is being captured, or was refused
  kSolved,          // the DOFs are solved (the frame that completes the neutral is the neutral face)
  kHeadFrameLost,   // fewer than 3 anchors seen: the DOFs are held
};

struct FrameRecord {
  std::uint64_t sequence = 0;
  double time_s = 0.0;
  bool tracking = false;       // the template is initialised
  bool neutral_ready = false;  // the neutral reference exists (DOFs are solved)
  FrameOutcome outcome = FrameOutcome::kNotTracking;
  std::string status;
  Eigen::Matrix3Xd world_mm;  // 3 × markers (filtered once the neutral exists)
  Eigen::Matrix3Xd head_mm;   // in the head frame, filtered
  // The head pose (world → head frame): filtered once the neutral exists, each frame's own during
  // the capture, the last one held while the head frame is lost; identity before any.
  Eigen::Isometry3d head_from_world = Eigen::Isometry3d::Identity();
  std::vector<bool> lost;
  std::vector<double> reprojection_px;
  Eigen::Matrix3Xd goals;  // the IK's goals (model units); empty where no DOFs were solved
  Eigen::VectorXd dofs;
  IkSummary ik;
  ExpressionEstimate expression;
  GazeMeasurement gaze;  // the pupils and the gaze (empty before the neutral, or without eyes)
  StageTimes times;
  TrackingResult tracking_result;   // candidates and 2-D positions, for overlays
  std::vector<bool> Found() const;  // per marker: measured in this frame (not lost)
};

// The template for a face's markers: names, roles, vertices and their layout (mm, camera-like
// axes: x right, y down, z away from the camera) for labelling at initialisation.
MarkerTemplate TemplateForFace(const FaceModel& face);

class Pipeline {
 public:
  // `face` is not owned and must outlive the pipeline.
  Pipeline(const LoadedFace* face, const StereoRig& rig, const ColourPredicate& predicate,
           const MarkerTemplate& marker_template, const PipelineOptions& options = {});

  // Tracking (predicate → blobs → template → triangulation), then the stages of ProcessMarkers.
  FrameRecord Process(const StereoFrame& frame);
  // Filter → head frame → neutral capture → RBF → IK → expression for markers measured elsewhere:
  // `world_mm` is 3 × the template's markers (mm, any fixed world frame), `found` says which
  // columns hold a measurement (a missing marker keeps its last head-frame position and is left
  // out of the IK), `time_s` increases from call to call. Throws InputError on mismatched sizes.
  FrameRecord ProcessMarkers(const Eigen::Matrix3Xd& world_mm, const std::vector<bool>& found, double time_s);

  // Uses a stored neutral reference (from a template file) instead of capturing one.
  void SetNeutral(const NeutralReference& neutral);
  const NeutralReference& neutral() const { return neutral_; }
  const RbfMap& marker_map() const { return map_; }
  const MarkerTemplate& marker_template() const { return tracker_.marker_template(); }
  const FaceDeformer& deformer() const { return deformer_; }
  const IkSolver& ik_solver() const { return ik_; }
  // Solves with a performer's own marker model (ik/performer.h); an empty model removes it.
  // Throws InputError for a model made for another face or other markers.
  void SetPerformer(const PerformerModel& performer);
  const ExpressionEstimator& expression_estimator() const { return *expression_; }
  // The eyes as placed in the head frame (null before a neutral, for a face without eyes, or with
  // track_gaze off).
  const EyeTracker* eye_tracker() const { return eye_tracker_.get(); }
  void Reset();  // forget tracks, neutral and DOFs

 private:
  // head_from_world for this frame's (filtered) markers; false when too few anchors.
  bool HeadFromWorld(const Eigen::Matrix3Xd& world, const std::vector<bool>& found, double dt,
                     Eigen::Isometry3d* head_from_world);
  using Clock = std::chrono::steady_clock;
  double StepTime(double time_s);  // dt since the previous frame
  // The stages after tracking; `r` holds the frame's world markers, lost flags and status.
  void SolveMarkers(const std::vector<bool>& found, double dt, Clock::time_point t0, Clock::time_point t1,
                    FrameRecord* r);
  void CollectNeutral(const Eigen::Matrix3Xd& world, const std::vector<bool>& found, FrameRecord* r);
  void FinishNeutral(const NeutralReference& neutral);
  // The eye stage after the markers' (`samples_before`: neutral samples before this frame).
  void TrackGaze(const StereoFrame& frame, size_t samples_before, bool neutral_before, FrameRecord* r);
  // The face's eyes placed in the head frame by the affine map that best takes the face's marker
  // vertices onto `head_mm` (the columns with `found`).
  std::vector<EyeGeometry> EyesInHead(const Eigen::Matrix3Xd& head_mm, const std::vector<bool>& found) const;

  const LoadedFace* face_;
  StereoRig rig_;
  PipelineOptions options_;
  MarkerTracker tracker_;
  MarkerFilter filter_;
  // The head pose, filtered as the world positions of the neutral markers it carries.
  MarkerFilter pose_filter_;
  FaceDeformer deformer_;
  IkSolver ik_;
  std::unique_ptr<ExpressionEstimator> expression_;
  std::unique_ptr<EyeTracker> eye_tracker_;
  // Per eye, how much of the open pupil shows by gaze (the face's lids), computed when the eyes
  // are first placed: it depends on the mesh and the lids alone, which a session does not change.
  mutable std::vector<OpenPupilShares> open_shares_;
  double lid_time_s_ = -1.0;  // when the lid DOFs were last set from the images
  std::vector<int> anchors_;
  double base_muscle_prior_mm2_ = 0.0;  // options.ik's, restored when the performer is removed
  std::shared_ptr<const DofPrior> base_prior_;

  NeutralReference neutral_;
  Eigen::Matrix3Xd neutral_anchor_frame_;  // anchors of the first neutral frame, in the head frame
  int excluded_anchor_ = -1;               // the anchor the last head frame left out (FitRigidRobust), or −1
  // Where each anchor sat in the head frame over the last frames that saw four or more of them
  // (a short running mean, columns of the template), to fit the frame to when only three are
  // seen: an anchor the expression has moved (the forehead in sadness) is then fitted where it
  // is, not where it was at neutral.
  Eigen::Matrix3Xd anchor_reference_;
  std::vector<Eigen::Matrix3Xd> neutral_samples_;
  std::vector<int> neutral_seen_;
  RbfMap map_;
  Eigen::Matrix3Xd last_head_;
  Eigen::Isometry3d last_head_from_world_ = Eigen::Isometry3d::Identity();  // the last frame's (filtered) pose
  double filter_gap_s_ = 0.0;  // time the filters have gone without a sample (head frame lost)
  Eigen::VectorXd dofs_;
  double last_time_s_ = -1.0;
  std::uint64_t marker_frames_ = 0;  // sequence numbers of ProcessMarkers frames
};

}  // namespace facecap
