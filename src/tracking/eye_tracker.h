// Gaze from the images (docs/method.md "Gaze from the images"). Stickers cannot go on the eyes,
// but the cameras see them: each eye's pupil is found in each view near where the head frame puts
// it, its ray is met with the eyeball (a sphere about the eye's centre of rotation), and the gaze
// is the direction from that centre to the pupil, in the face model's axes.
//
//  - FindPupil (one view): the iris is the disc darker than its ring (a matched filter of the iris
//    radius over the search region), and the pupil the black disc inside it, placed by its
//    coverage centroid (each pixel's share of the pupil from its luma between the iris level and
//    the pupil level, as the sticker centroids are). A lid over part of the iris moves neither.
//    A pupil too little of which shows (a closing lid) is not found.
//  - EyeTracker: the eyes' centres are calibrated from the neutral capture (the performer looks
//    straight ahead): the pupil triangulated from both views, averaged, less the eyeball's radius
//    along the face's forward direction at that eye. Each frame then intersects each view's pupil
//    ray with the eyeball (both views averaged), so the stereo depth's noise does not enter.
//  - The lids: the neutral also gives the open eye's pupil (its visible fraction, its iris's
//    contrast); a view whose iris stands out far less is looking at a shut lid, and the closure
//    is 1 − the visible share of the pupil's upper half relative to the open eye's at the gaze
//    that view measures (the neutral's, scaled by the face's OpenPupilShares).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <string>
#include <vector>

#include "capture/frame.h"
#include "tracking/stereo_rig.h"

namespace facecap {

struct EyeTrackerOptions {
  // The pupil is searched within this distance (mm, on the eyeball) of where it sits at gaze 0:
  // the face's gaze range (±35°: 7 mm on a 12 mm eyeball) and a margin for a misplaced eye.
  double search_radius_mm = 9.0;
  // The iris must be at least this much darker (grey levels) than the ring around it (sclera and
  // lids), and the pupil than the iris. A pupil that does not stand out of its iris (a dark
  // brown iris in daylight) leaves the iris to be placed by its own coverage, if it stands
  // `min_dark_iris_contrast` out of its ring: shading between the lids alone does not.
  double min_iris_contrast = 12.0;
  double min_pupil_contrast = 12.0;
  double min_dark_iris_contrast = 60.0;
  // A pupil showing less than this fraction of its area is taken as covered (a closing lid).
  double min_visible_fraction = 0.35;
  // A lid swings from open to shut, or back, in no less than this (s; the fastest blinks close in
  // about 50 ms): the blink DOF moves at most the frame's time over it per frame (LimitLidSwing),
  // so that an iris the cameras miss for one frame does not blink the face. 0: no limit.
  double min_lid_swing_s = 0.05;
  void Validate() const;  // throws InputError
};

struct PupilObservation {
  bool found = false;  // placed, for the gaze (`upper_visible` is read whenever the pupil shows)
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // facecap's convention (centres at + 0.5)
  double iris_contrast = 0.0;                       // grey levels, ring − iris
  // The same over the ring's level above black, and the pupil's darkest level above black over
  // the ring's (0: black; 1: no darker than the ring): both stay as the light dims.
  double iris_relative_contrast = 0.0;
  double pupil_to_ring = 1.0;
  double pupil_contrast = 0.0;    // grey levels, iris − pupil (0: placed by the iris)
  double visible_fraction = 0.0;  // of the pupil's (or iris's) expected area
  // The same of its upper half alone (image rows above its centre), which a closing upper lid
  // hides first and a lower lid, as the eye looks down, does not reach.
  double upper_visible = 0.0;
};

// The pupil in one view near `expected_px` (all sizes in pixels at the eye's depth).
PupilObservation FindPupil(const Image& image, const Eigen::Vector2d& expected_px, double search_radius_px,
                           double iris_radius_px, double pupil_radius_px, const EyeTrackerOptions& options = {});

// How much of an open eye's pupil shows, by gaze: the visible share of its upper half relative
// to that looking straight ahead (from the face's lids, muscle/eyes.h OpenPupilUpperShare), on a
// regular grid of yaw and pitch (radians). Looking up and toward the nose the upper lid's arch
// comes over the pupil: the default head shows half of its upper half at yaw 17°, pitch 11°.
struct OpenPupilShares {
  double yaw_min = 0.0, pitch_min = 0.0, step = 0.0;
  int yaws = 0, pitches = 0;
  std::vector<double> share;  // share[pitch index · yaws + yaw index]
  // Bilinear, the gaze clamped onto the grid; 1 without a grid.
  double At(double yaw, double pitch) const;
};

// One eye of the face, placed in the performer's head frame (mm).
struct EyeGeometry {
  std::string name;
  Eigen::Vector3d centre_in_head = Eigen::Vector3d::Zero();  // the centre of rotation
  // The face model's axes at the eye, as seen from the head frame (model_from_head's linear part
  // at the eye, normalised to a rotation): gaze 0 looks along its third row.
  Eigen::Matrix3d model_from_head = Eigen::Matrix3d::Identity();
  double radius_mm = 12.0;  // centre to pupil
  double iris_radius_mm = 5.8;
  double pupil_radius_mm = 2.4;
  OpenPupilShares open_shares;  // empty: the open eye shows as much at every gaze
  Eigen::Vector3d ForwardInHead() const { return model_from_head.row(2).transpose(); }
};

struct EyeMeasurement {
  std::array<PupilObservation, 2> views;  // left, right
  bool found = false;                     // the pupil seen in at least one view
  Eigen::Vector3d pupil_in_world = Eigen::Vector3d::Zero();
  double yaw = 0.0, pitch = 0.0;  // radians, the face's gaze convention (yaw > 0 toward model +x)
  // How far the lids are closed, 0 open (as at the neutral) … 1 closed: the views that see the eye
  // combined by CombineViewClosures.
  double closure = 0.0;
  bool closure_valid = false;  // some view saw where the eye is
};

struct GazeMeasurement {
  std::vector<EyeMeasurement> eyes;
  bool valid = false;             // some eye was found
  double yaw = 0.0, pitch = 0.0;  // radians, the mean over the eyes found
};

// One view's reading of an eye's lids: its closure (1 − the visible share of the pupil's upper
// half relative to the open eye's at the view's gaze: the neutral's, times OpenPupilShares) and
// whether the iris vanished from it (`shut`: it stood out of its ring by less than
// EyeTracker::kShutIrisContrast of the neutral's, each relative to the ring's light, and no black
// pupil showed).
struct ViewClosure {
  double closure = 0.0;
  bool shut = false;
};

// An eye's closure from the views that see it: the mean over the views whose iris shows; 1 when
// every view lost its iris. A lid shut is shut for every camera, so an iris that one view misses
// while another sees it was missed (far to a side, foreshortened), not covered. NaN for no view.
double CombineViewClosures(const std::vector<ViewClosure>& views);

// The blink DOF after a frame: `measured` brought within `dt_s / min_swing_s` of `previous` (a lid
// swings its whole range in no less than `min_swing_s`); `measured` itself when either time is not
// positive.
double LimitLidSwing(double previous, double measured, double dt_s, double min_swing_s);

// The gaze angles of a direction given in the face model's axes: yaw about +y toward +x, then
// pitch up (muscle/deformer.h GazeRotation's convention).
Eigen::Vector2d GazeAnglesOf(const Eigen::Vector3d& direction_in_model);

class EyeTracker {
 public:
  // A view's iris must stand out of its ring by this share of the neutral's (open eyes: 0.8–1.2
  // of it over the default head's takes; a shut lid's crease 0.3–0.6).
  static constexpr double kShutIrisContrast = 0.65;
  // A pupil whose darkest level, above black, is at most this share of its ring's is black: the
  // eye is open whatever its iris's contrast (open eyes 0.00–0.07 over the default head's takes,
  // a dimmed and turned light included; a shut lid's darkest crease 0.23–0.66).
  static constexpr double kBlackPupil = 0.15;
  // A view's closure is read against at least this share of the neutral's open pupil: where the
  // open lids themselves hide nearly all of it (far up toward a corner), what shows says little.
  static constexpr double kLeastOpenShare = 0.25;

  EyeTracker(const StereoRig& rig, std::vector<EyeGeometry> eyes, const EyeTrackerOptions& options = {});

  const std::vector<EyeGeometry>& eyes() const { return eyes_; }

  // Finds each eye's pupil in both views, with the head at `world_from_head`, and the gaze.
  GazeMeasurement Measure(const StereoFrame& frame, const Eigen::Isometry3d& world_from_head) const;

  // Neutral calibration: frames of the neutral capture (gaze straight ahead, lids open), then
  // Finish, which moves each eye's centre to the eyeball's radius behind its mean triangulated
  // pupil, and takes the mean visible share of the pupil's upper half as the open eye's. An eye whose pupil both
  // views saw in fewer than `min_frames` keeps its centre (and an open fraction of 1); the
  // message says so.
  void AddNeutralFrame(const StereoFrame& frame, const Eigen::Isometry3d& world_from_head);
  std::string FinishNeutral(int min_frames = 2);

 private:
  EyeMeasurement MeasureEye(const StereoFrame& frame, int eye, const Eigen::Isometry3d& world_from_head) const;

  StereoRig rig_;
  std::vector<EyeGeometry> eyes_;
  EyeTrackerOptions options_;
  std::vector<Eigen::Vector3d> neutral_sum_;  // per eye, triangulated pupils in the head frame
  std::vector<int> neutral_count_;
  std::vector<double> neutral_pupil_sum_;  // per eye, the pupil's visible fraction over the views
  std::vector<int> neutral_pupil_count_;
  std::vector<double> open_pupil_;            // per eye, the pupil's visible fraction with the lids open
  std::vector<double> neutral_contrast_sum_;  // per eye, the iris's relative contrast to its ring
  std::vector<double> open_contrast_;         // per eye, at the neutral (0: no check)
};

}  // namespace facecap
