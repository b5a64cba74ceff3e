// The rig's extrinsics from the stickers themselves, without a calibration board
// (docs/method.md "Calibration from the stickers"): over a short take in which the performer
// turns and nods the head, the blobs of each frame are matched between the views by the shift
// that carries most of the left view's blobs onto the right's; the pooled matches give the
// essential matrix (OpenCV's five-point RANSAC) and the pose between the cameras (up to scale),
// refined by minimising the Sampson distance of every match (Eigen's Levenberg–Marquardt); the
// frames are then matched again inside the epipolar band and the pose refined once more. The
// scale comes from the typed baseline, or from the measured distance between two named
// stickers, each frame's triangulated stickers named by fitting the template's layout.
//
// One turn is weakly seen: about the axis normal to the baseline and the view, it moves the
// right view's points along their epipolar lines, and the face fills too little of the image for
// the lines' slow convergence to pin it (0.1° moves a point 0.03 px off its line). Its error
// changes every disparity alike, which the sticker-distance scale takes up at the face's depth.
// The intrinsics are given (a chessboard calibration, or a typed focal length).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "tracking/marker_template.h"
#include "tracking/stereo_rig.h"

namespace facecap {

// One stereo frame's blob centroids (pixels, facecap's convention), in no particular order.
struct StereoBlobs {
  std::vector<Eigen::Vector2d> left, right;
};

struct MarkerCalibrationOptions {
  // A right blob matches a left blob moved by the frame's common shift within this distance:
  // the disparity of stickers a few centimetres nearer or farther than the others differs by a
  // few pixels at a metre.
  double match_tolerance_px = 12.0;
  double ransac_threshold_px = 1.0;  // the five-point RANSAC's inlier distance
  double epipolar_gate_px = 2.5;     // the second matching's band about the epipolar line
  int max_correspondences = 6000;    // pooled matches used by the RANSAC and the refinement
  int min_correspondences = 300;
  int min_blobs = 5;  // a frame with fewer blobs in a view is skipped
  // A take of which one homography explains more is refused (see homography_fraction).
  double max_homography_fraction = 0.8;
  // The scale: the baseline (mm) when > 0; else the distance (mm) between the stickers named
  // sticker_a and sticker_b of the template, measured on the performer's face.
  double baseline_mm = 0.0;
  std::string sticker_a, sticker_b;
  double sticker_distance_mm = 0.0;
  void Validate() const;  // InputError naming the option
};

struct MarkerCalibrationSummary {
  int frames = 0;            // frames given
  int frames_matched = 0;    // frames with matches in the final pass
  int cluttered_frames = 0;  // skipped: a view with more than three blobs per template sticker
  int correspondences = 0;   // matches in the final pass
  int inliers = 0;           // of those, within the RANSAC distance of their epipolar line
  double epipolar_rms_px = 0.0, epipolar_median_px = 0.0;  // over the final matches
  // The fraction of the pooled matches that one homography maps within the RANSAC distance:
  // near 1 for a take that cannot fix the pose (flat, or still).
  double homography_fraction = 0.0;
  double baseline_mm = 0.0;
  std::string scale_from;   // what set the scale, for people
  int labelled_frames = 0;  // frames whose stickers the template's layout named
  int scale_frames = 0;     // frames whose labelled stickers gave the scale (sticker distance)
  std::string BriefReport() const;
};

// Returns the rig: `left` and `right` intrinsics as given, the pose between them from the
// frames. InputError when too few frames show matching stickers, one homography explains the
// take (too flat or still), or the named stickers are not told apart; the message says what to
// record.
StereoRig CalibrateRigFromMarkers(const std::vector<StereoBlobs>& frames, const CameraIntrinsics& left,
                                  const CameraIntrinsics& right, const MarkerTemplate& templ,
                                  const MarkerCalibrationOptions& options, MarkerCalibrationSummary* summary);

// Exposed for tests. The matches of one frame by the common shift: for each left blob the index
// of its right blob or −1.
std::vector<int> MatchBlobsByShift(const std::vector<Eigen::Vector2d>& left, const std::vector<Eigen::Vector2d>& right,
                                   double tolerance_px);

}  // namespace facecap
