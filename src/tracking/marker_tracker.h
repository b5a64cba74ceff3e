// The marker tracker (method.md §5, Alg. 1): finds the template's markers in each stereo frame
// and triangulates them.
//
// Initialisation: when at least the expected number of candidates is seen in both views, they
// are paired by the epipolar constraint (with a depth-consistency term that settles markers on
// one epipolar line, e.g. the face's mid-line in a vertical rig), triangulated, and labelled by
// aligning the template's layout to them (assignment + similarity fit, iterated).
// Tracking: each marker is searched only in a region around its prediction (position +
// velocity); candidates are assigned one-to-one (minimum total distance); a marker needs both
// views, the epipolar constraint and a small reprojection error. Once a neutral reference is
// known, a rigid fit of the anchors (leaving out one an expression moved) gates every marker against its neutral
// head-frame position (catching label swaps), lets a marker that moves on continuously from its last place go further
// (the chin of an open jaw), and predicts a lost marker where it was last seen relative to the head. Loss: a marker
// with no acceptable candidate keeps its previous position and is flagged lost.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "capture/frame.h"
#include "tracking/blob_detector.h"
#include "tracking/marker_template.h"
#include "tracking/stereo_rig.h"

namespace facecap {

struct TrackerOptions {
  BlobDetectorOptions blobs;
  double search_radius_px = 12.0;      // half-size of the search region around a prediction
  double lost_radius_growth_px = 2.0;  // per lost frame
  double max_search_radius_px = 40.0;
  double max_epipolar_px = 3.0;
  double max_reprojection_px = 2.5;
  // Gates in the head frame (they need a neutral reference). A marker found again after a loss,
  // or relabelled by a recovery, lies within `max_neutral_deviation_mm` of its neutral place. A
  // marker that goes on from its last place may lie as far as `max_excursion_mm` from it (the
  // chin of a wide-open jaw moves 30–45 mm) when it moved no faster than `max_face_speed_mm_s`
  // (plus `continuity_slack_mm` of noise, at most `max_continuity_step_mm`: short of the 20–35 mm
  // between neighbouring stickers, so a track cannot step onto a neighbour) since it was last seen there
  // (docs/method.md §5.3).
  double max_neutral_deviation_mm = 25.0;
  double max_excursion_mm = 50.0;
  double max_face_speed_mm_s = 300.0;
  double continuity_slack_mm = 3.0;
  double max_continuity_step_mm = 15.0;
  // The head model leaves out an anchor this far (mm) from where the others put it
  // (FitRigidRobust); 0 keeps every anchor. The pipeline sets it to its own head-frame value.
  double anchor_outlier_mm = 1.5;
  double init_min_depth_mm = 300.0;
  double init_max_depth_mm = 3000.0;
  double init_max_layout_rms_mm = 20.0;  // labelling fit must be at least this good
  // Initialisation pairs the views' blobs by epipolar cost (px) plus this much per mm that the
  // pair's depth lies off the pairs' median depth (the face is one surface, a mirror image of
  // the rig's geometry is not).
  double init_depth_cost_px_per_mm = 0.1;
  // It keeps the largest set of triangulated points within a ball of this many times the
  // template layout's radius (blue things elsewhere pair up and triangulate too, far from the
  // head), and labels them by this many rounds of similarity fit and assignment.
  double init_face_ball_factor = 1.5;
  int init_label_iterations = 8;
  int reinitialise_after_frames = 30;  // every marker lost this long → start over
  // Tracking is poor while fewer than this fraction of the markers are found (or, with a neutral
  // reference, fewer than three anchors: a rigid frame needs three). Poor for
  // `reinitialise_after_frames`, a fresh initialisation is tried every `recover_every_frames`
  // and kept only when its labels fit the neutral's anchors within `recover_max_rms_mm` (RMS).
  double poor_found_fraction = 0.75;
  int recover_every_frames = 10;
  double recover_max_rms_mm = 5.0;
  bool full_frame = false;  // detect over the whole images every frame (as the paper), not in ROIs
  // Triangulate each marker at the left camera's instant: the right view's position is moved
  // along its image velocity (from its previous frame) by the two frames' timestamp difference.
  // Unsynchronised cameras capture a pair up to half a frame apart; triangulating the two views
  // of a moving sticker as they are puts it off its ray (docs/method.md "Unsynchronised cameras").
  bool align_views = true;
  // Rolling shutter: each camera reads its rows out over this time, row y at its frame's stamp
  // + readout · y / height; with align_views every marker is brought to the left camera's stamp
  // (its first row) from the row it was seen on. 0: a global shutter.
  double readout_ms = 0.0;
  // The chroma of BGR frames (image folders, videos, Motion-JPEG webcams: decoded, so 4:2:0 and
  // quantised), which decides where the blob centroid takes a pixel's sticker coverage from.
  ChromaSampling decoded_chroma = ChromaSampling::kHalfBoth;
  // A marker whose blob in either view has less than this fraction of its usual area (a running
  // mean over the frames it was found in) is taken as partly hidden and flagged lost.
  double partial_area_fraction = 0.25;
  // A marker with no blob in its search region is looked for again as a colour that differs from
  // the region's median chroma by at least `rescue_contrast` levels within `rescue_angle_deg` of
  // the predicate's hue (ColourPredicate::RelativeTo); 0 turns this off.
  double rescue_contrast = 12.0;
  double rescue_angle_deg = 30.0;
  int rescue_rim_px = 2;  // a rescued blob this close to another sticker's box is that sticker's rim
  // A marker lost for at most this many frames is rescued too, around where it was last seen
  // relative to the head (0: only a marker found in the previous frame). Longer, the rescue
  // finds the visible piece of a sticker coming out from behind a hand (10 mm off in depth).
  int rescue_lost_frames = 3;
  // The rate of the running mean of each marker's blob area (per frame found).
  double typical_area_rate = 0.1;
  void Validate() const;
};

struct TrackingResult {
  bool initialised = false;
  std::string status;      // one line for the status bar
  Eigen::Matrix3Xd world;  // 3 × markers, mm; lost markers keep their last position
  std::vector<bool> lost;
  std::vector<Eigen::Vector2d> left, right;  // per marker, pixels
  std::vector<double> reprojection_px;       // per marker (0 when lost)
  std::vector<Blob> left_candidates, right_candidates;
  int found = 0;
};

class MarkerTracker {
 public:
  MarkerTracker(const StereoRig& rig, const ColourPredicate& predicate, MarkerTemplate templ,
                const TrackerOptions& options = {});

  TrackingResult Track(const StereoFrame& frame);
  void Reset();  // forget the tracks (the neutral reference is kept)

  const MarkerTemplate& marker_template() const { return template_; }
  void SetNeutral(const NeutralReference& neutral);
  bool initialised() const { return initialised_; }
  const ColourPredicate& predicate() const { return predicate_; }
  ColourPredicate& mutable_predicate() { return predicate_; }

 private:
  bool Initialise(const StereoFrame& frame, TrackingResult* result);
  void TrackStep(const StereoFrame& frame, TrackingResult* result);
  // TrackStep's parts, in order, and the per-frame state they share (marker_tracker.cpp).
  struct StepState;
  void FitHeadModel(StepState* step);                // the rigid fit of the tracked anchors to the neutral (if any)
  void PredictSearchRegions(StepState* step) const;  // each marker's predicted position and region per view
  // View v's candidates in the regions, assigned one-to-one to the markers (with the rescue).
  void FindCandidates(const Image& image, int v, StepState* step, TrackingResult* result) const;
  // Looks again, relative to the region's background colour, for the tracked markers left without a blob.
  void RescueFaded(const Image& image, int v, std::vector<Blob>* blobs, StepState* step) const;
  // Gates and triangulates each marker, updating its track; returns how many were found.
  int AcceptMarkers(const StereoFrame& frame, const StepState& step, TrackingResult* result);
  // Counts lost and poor frames; re-initialises or tries a recovery when the loss lasts.
  void UpdateLossAndRecover(const StereoFrame& frame, int found, TrackingResult* result);
  // The tracked markers sit where the neutral reference puts them, up to a rigid motion of the
  // anchors (true without a neutral).
  bool ConsistentWithNeutral() const;
  // The head-frame gate of AcceptMarkers for marker m seen at `in_head` (options' comment).
  bool ContinuousOrNearNeutral(int m, const Eigen::Vector3d& in_head, std::int64_t stamp_ns) const;
  void Fill(TrackingResult* result) const;

  StereoRig rig_;
  ColourPredicate predicate_;
  MarkerTemplate template_;
  TrackerOptions options_;
  BlobDetector detector_;
  bool initialised_ = false;
  int all_lost_frames_ = 0;
  int poor_frames_ = 0;                     // consecutive frames with a quarter of the markers, or the head model, lost
  int excluded_anchor_ = -1;                // the anchor the head model left out last frame (hysteresis)
  std::int64_t last_stamp_ns_[2] = {0, 0};  // the previous frame's left and right timestamps
  StereoFrame converted_;                   // BGR frames as YUYV (Track)
  std::vector<std::array<double, 2>> typical_area_;  // per marker and view, pixels (0: none yet)
  // Where each marker was last accepted in the head frame and when (the left stamp); NaN when it
  // was not accepted with a head model since the last (re)initialisation.
  Eigen::Matrix3Xd last_in_head_;
  std::vector<std::int64_t> last_seen_ns_;
  void ForgetLastSeen();
  std::array<ChromaSampling, 2> sampling_{ChromaSampling::kHalfHorizontal, ChromaSampling::kHalfHorizontal};
  Eigen::Matrix3Xd world_;
  std::vector<double> reprojection_;
};

}  // namespace facecap
