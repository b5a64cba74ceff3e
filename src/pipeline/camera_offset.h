// The time offset between two videos recorded by cameras started at different moments, from the
// markers' own motion (docs/method.md "Offset between two videos").
//  1. Coarse: in each view independently, the stickers' median image motion per frame (each
//     blob's displacement from its nearest blob in the previous frame); the lag that best
//     correlates the two views' motion (normalised cross-correlation over ±max_offset_s), refined
//     to a fraction of a frame by a parabola through the peak.
//  2. Fine: the videos paired at the coarse offset and tracked; with the right view brought to
//     the left's instant along its image velocity, a wrong offset δ moves the right marker by
//     v·δ off its epipolar line. The signed epipolar distances, linear in δ, give δ (with a
//     constant for the rig's own epipolar bias) by least squares, twice, leaving out samples
//     beyond 3 robust σ; re-paired and solved again until δ < 0.2 ms.
#pragma once

#include <string>

#include "capture/source_factory.h"
#include "tracking/colour_predicate.h"
#include "tracking/marker_template.h"
#include "tracking/stereo_rig.h"

namespace facecap {

struct CameraOffsetEstimate {
  double offset_ms = 0.0;           // the right video's start after the left's, on the left's clock
  double coarse_ms = 0.0;           // from the motion's cross-correlation alone
  double correlation = 0.0;         // its normalised peak (1: the two views move alike)
  int samples = 0;                  // marker samples of the fine stage
  double epipolar_px_before = 0.0;  // RMS signed epipolar distance at the coarse offset
  double epipolar_px_after = 0.0;   // and at the estimate
  std::string Report() const;
};

// `videos` must be two videos (kVideos); its own offset is ignored. Throws InputError when the
// views show too few stickers, the performer does not move, or the offset lies beyond
// max_offset_s.
CameraOffsetEstimate EstimateCameraOffset(const SourceSpec& videos, const StereoRig& rig,
                                          const ColourPredicate& predicate, const MarkerTemplate& templ,
                                          double max_offset_s = 5.0);

}  // namespace facecap
