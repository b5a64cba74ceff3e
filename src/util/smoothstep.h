// The smoothstep ramp that the eyelids' weights (muscle/deformer.cpp) and the synthetic blinks
// (synth/gaze_motion.cpp) are shaped by.
#pragma once

#include <algorithm>

namespace facecap {

// 0 at or below e0, 1 at or above e1, 3t² − 2t³ between (t = (x − e0)/(e1 − e0)); e0 < e1.
inline double Smoothstep(double x, double e0, double e1) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

}  // namespace facecap
