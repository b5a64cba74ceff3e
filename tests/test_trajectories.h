// Shared helpers of the marker trajectory tests: trajectories with gaps, comparing them, expecting an InputError.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "interchange/marker_trajectories.h"
#include "util/error.h"

namespace facecap {
namespace {

inline constexpr double kTextTol = 1e-9;   // text keeps every digit
inline constexpr double kFloatTol = 1e-3;  // float32 at ~1000 mm
inline constexpr double kRate = 60.0;

// Markers moving on smooth paths around a head 1 m away, with gaps: marker 1 missing for frames
// 5–14, marker 2 missing in frame 0, and every marker missing in frame 20.
inline MarkerTrajectories MakeTrajectories(int frames = 40, int markers = 4, bool residuals = true) {
  MarkerTrajectories t;
  for (int j = 0; j < markers; ++j) t.names.push_back(j == 0 ? "forehead" : "M" + std::to_string(j));
  t.rate_hz = kRate;
  for (int f = 0; f < frames; ++f) {
    Eigen::Matrix3Xd p(3, markers);
    std::vector<bool> v(static_cast<size_t>(markers), true);
    for (int j = 0; j < markers; ++j) {
      p.col(j) = Eigen::Vector3d(30.0 * j - 45.0 + 5.0 * std::sin(0.1 * f + j),
                                 -20.0 + 3.0 * std::cos(0.07 * f * (j + 1)), 1000.0 + 2.0 * j + 0.37 * f);
    }
    if (markers > 1 && f >= 5 && f < 15) v[1] = false;
    if (markers > 2 && f == 0) v[2] = false;
    if (f == 20) v.assign(v.size(), false);
    t.AddFrame(f / kRate, p, v);
    if (residuals) {
      Eigen::VectorXd r(markers);
      for (int j = 0; j < markers; ++j) r[j] = v[j] ? 0.05 * ((f + j) % 20) : std::nan("");
      t.residual_mm.push_back(r);
    }
  }
  return t;
}

inline void ExpectSame(const MarkerTrajectories& a, const MarkerTrajectories& b, double tol) {
  ASSERT_EQ(a.names, b.names);
  EXPECT_NEAR(a.rate_hz, b.rate_hz, 1e-4);
  ASSERT_EQ(a.frames(), b.frames());
  for (int f = 0; f < a.frames(); ++f) {
    EXPECT_NEAR(a.time_s[f], b.time_s[f], 1e-6) << "frame " << f;
    for (int j = 0; j < a.markers(); ++j) {
      ASSERT_EQ(a.valid[f][j], b.valid[f][j]) << "frame " << f << " marker " << j;
      if (a.valid[f][j]) {
        EXPECT_LT((a.positions_mm[f].col(j) - b.positions_mm[f].col(j)).cwiseAbs().maxCoeff(), tol)
            << "frame " << f << " marker " << j;
      } else {
        EXPECT_FALSE(b.positions_mm[f].col(j).allFinite()) << "a gap reads as NaN";
      }
    }
  }
}

template <typename F>
inline void ExpectInputError(F&& f, const std::string& fragment) {
  try {
    f();
    ADD_FAILURE() << "no InputError; expected one mentioning '" << fragment << "'";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace facecap
