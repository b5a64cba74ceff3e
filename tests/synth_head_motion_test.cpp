// The synthetic head motion (synth/head_motion.h): bounded, smooth and seeded.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "synth/head_motion.h"

namespace facecap {
namespace {

TEST(SynthHeadMotion, BoundedSmoothAndSeeded) {
  HeadMotionOptions o;
  const HeadMotion a(o, 7), b(o, 7), c(o, 8);
  double max_rot = 0.0, max_tr = 0.0, max_step = 0.0;
  std::array<double, 6> prev = a.ComponentsAt(0.0);
  for (int i = 1; i <= 3000; ++i) {
    const double t = i / 100.0;
    const std::array<double, 6> x = a.ComponentsAt(t);
    for (int k = 0; k < 6; ++k) {
      (k < 3 ? max_rot : max_tr) = std::max(k < 3 ? max_rot : max_tr, std::abs(x[k]));
      max_step = std::max(max_step, std::abs(x[k] - prev[k]) * (k < 3 ? 180.0 / std::numbers::pi : 1.0));
    }
    prev = x;
    EXPECT_TRUE(a.MotionAt(t).isApprox(b.MotionAt(t)));
  }
  EXPECT_LE(max_rot, 10.0 * std::numbers::pi / 180.0 + 1e-12);
  EXPECT_GT(max_rot, 3.0 * std::numbers::pi / 180.0);
  EXPECT_LE(max_tr, 20.0 + 1e-12);
  EXPECT_GT(max_tr, 5.0);
  EXPECT_LT(max_step, 0.6);  // degrees or mm per 10 ms: smooth
  EXPECT_FALSE(a.MotionAt(1.0).isApprox(c.MotionAt(1.0)));
  o.enabled = false;
  EXPECT_TRUE(HeadMotion(o, 7).MotionAt(2.0).isApprox(Eigen::Isometry3d::Identity()));
}

}  // namespace
}  // namespace facecap
