// The synthetic eye movements (synth/gaze_motion.h): straight ahead until start_s, seeded,
// bounded, saccades no faster than the minimum-jerk peak, mostly fixations, a schedule that
// repeats continuously, bad options refused; and the performer's gaze DOFs carrying them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "synth/gaze_motion.h"
#include "synth/performer.h"
#include "synth_test_util.h"
#include "util/error.h"

namespace facecap {
namespace {

using synth_test::DefaultFace;

constexpr double kDeg = 180.0 / std::numbers::pi;

GazeMotionOptions Enabled() {
  GazeMotionOptions o;
  o.enabled = true;
  return o;
}

void ExpectRefused(const GazeMotionOptions& o, const std::string& field) {
  try {
    o.Check();
    ADD_FAILURE() << "no InputError; expected one naming '" << field << "'";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

TEST(SynthGazeMotion, StraightAheadBeforeStartAndAtTheFirstFixation) {
  const GazeMotionOptions o = Enabled();
  const GazeMotion g(o, 3);
  for (const double t : {-1.0, 0.0, 0.7, o.start_s - 1e-9, o.start_s, o.start_s + 0.5 * o.min_fixation_s}) {
    EXPECT_EQ(g.YawPitchAt(t), Eigen::Vector2d::Zero()) << "t = " << t;
  }
  GazeMotionOptions off = o;
  off.enabled = false;
  const GazeMotion none(off, 3);
  for (int i = 0; i <= 200; ++i) EXPECT_EQ(none.YawPitchAt(0.1 * i), Eigen::Vector2d::Zero());
}

TEST(SynthGazeMotion, Seeded) {
  const GazeMotionOptions o = Enabled();
  const GazeMotion a(o, 7), b(o, 7), c(o, 8);
  bool differs = false;
  for (int i = 0; i <= 3000; ++i) {
    const double t = 0.01 * i;
    EXPECT_EQ(a.YawPitchAt(t), b.YawPitchAt(t)) << "t = " << t;
    differs = differs || a.YawPitchAt(t) != c.YawPitchAt(t);
  }
  EXPECT_TRUE(differs);
}

TEST(SynthGazeMotion, BoundedFixationsAndMinimumJerkSaccades) {
  const GazeMotionOptions o = Enabled();
  const GazeMotion g(o, 11);
  constexpr double kDt = 1e-3;
  constexpr int kSteps = 120000;  // 120 s
  double max_yaw = 0.0, max_pitch = 0.0, max_speed = 0.0;
  int moving_steps = 0, steps_after_start = 0, saccades = 0;
  bool was_moving = false;
  Eigen::Vector2d prev = g.YawPitchAt(0.0);
  for (int i = 1; i <= kSteps; ++i) {
    const double t = i * kDt;
    const Eigen::Vector2d x = g.YawPitchAt(t);
    max_yaw = std::max(max_yaw, std::abs(x.x()));
    max_pitch = std::max(max_pitch, std::abs(x.y()));
    const double speed = kDeg * (x - prev).norm() / kDt;  // deg/s
    max_speed = std::max(max_speed, speed);
    const bool moving = speed > 1.0;
    if (t > o.start_s) {
      ++steps_after_start;
      moving_steps += moving ? 1 : 0;
      saccades += moving && !was_moving ? 1 : 0;
    }
    was_moving = moving;
    prev = x;
  }
  EXPECT_LE(max_yaw * kDeg, o.max_yaw_deg + 1e-9);
  EXPECT_LE(max_pitch * kDeg, o.max_pitch_deg + 1e-9);
  EXPECT_GT(max_yaw * kDeg, 0.8 * o.max_yaw_deg);
  EXPECT_GT(max_pitch * kDeg, 0.8 * o.max_pitch_deg);
  // The minimum-jerk peak is 1.875 × the mean speed, and a saccade's mean is at most the option.
  EXPECT_LE(max_speed, 1.9 * o.saccade_speed_deg_s + 1e-6);
  EXPECT_GT(max_speed, 0.5 * o.saccade_speed_deg_s);
  const double moving_fraction = static_cast<double>(moving_steps) / steps_after_start;
  EXPECT_GT(moving_fraction, 0.03);
  EXPECT_LT(moving_fraction, 0.20);
  EXPECT_GE(saccades, 60);
  EXPECT_LE(saccades, static_cast<int>(120.0 / o.min_fixation_s) + 1);
}

TEST(SynthGazeMotion, RepeatsContinuouslyAfterTheHorizon) {
  const GazeMotionOptions o = Enabled();
  const GazeMotion g(o, 5);
  constexpr double kEps = 1e-6;
  const double end = o.start_s + GazeMotion::kPeriodS;
  // The schedule ends and starts straight ahead.
  EXPECT_LT((g.YawPitchAt(end - kEps) - g.YawPitchAt(end + kEps)).norm(), 1e-9);
  EXPECT_LT(g.YawPitchAt(end - kEps).norm(), 1e-9);
  EXPECT_LT((g.YawPitchAt(600.0 - kEps) - g.YawPitchAt(600.0 + kEps)).norm(), 1e-3);
  bool moved = false;
  for (int i = 0; i <= 400; ++i) {
    const double t = o.start_s + 0.05 * i;
    const Eigen::Vector2d first = g.YawPitchAt(t);
    EXPECT_LT((g.YawPitchAt(t + GazeMotion::kPeriodS) - first).norm(), 1e-9) << "t = " << t;
    moved = moved || first.norm() > 0.0;
  }
  EXPECT_TRUE(moved);
}

TEST(SynthGazeMotion, RefusesBadOptions) {
  GazeMotionOptions o = Enabled();
  EXPECT_NO_THROW(o.Check());
  o.min_fixation_s = 1.5;
  o.max_fixation_s = 1.0;
  ExpectRefused(o, "min_fixation_s");
  o = Enabled();
  o.saccade_speed_deg_s = -300.0;
  ExpectRefused(o, "saccade_speed_deg_s");
  o = Enabled();
  o.min_fixation_s = 0.0;
  ExpectRefused(o, "min_fixation_s");
  o = Enabled();
  o.max_yaw_deg = -1.0;
  ExpectRefused(o, "max_yaw_deg");
  o = Enabled();
  o.max_pitch_deg = std::nan("");
  ExpectRefused(o, "max_pitch_deg");
  o = Enabled();
  o.min_saccade_s = -0.01;
  ExpectRefused(o, "min_saccade_s");
  EXPECT_THROW((void)GazeMotion(o, 1), InputError);
}

TEST(SynthGazeMotion, DrivesThePerformersGazeDofs) {
  const LoadedFace& face = DefaultFace();
  ASSERT_TRUE(face.face.HasGaze());
  const Script script = PerformanceByName(face, "happiness");
  SynthOptions off;
  off.seed = 9;
  SynthOptions on = off;
  on.gaze.enabled = true;
  const SyntheticPerformer still(&face.face, script, off), looking(&face.face, script, on);
  const GazeMotion truth(on.gaze, on.seed);
  const int yaw = face.face.GazeYawDof(), pitch = face.face.GazePitchDof();
  bool moved = false;
  for (int i = 0; i <= 80; ++i) {
    const double t = 0.05 * i;  // 0 … 4 s
    const Eigen::VectorXd a = still.DofsAt(t), b = looking.DofsAt(t);
    const Eigen::Vector2d g = truth.YawPitchAt(t);  // radians, the gaze DOFs' units
    ASSERT_EQ(a.size(), b.size());
    EXPECT_NEAR(b[yaw], a[yaw] + g.x(), 1e-12) << "t = " << t;
    EXPECT_NEAR(b[pitch], a[pitch] + g.y(), 1e-12) << "t = " << t;
    for (Eigen::Index k = 0; k < a.size(); ++k) {
      if (k == yaw || k == pitch) continue;
      EXPECT_EQ(a[k], b[k]) << "DOF " << k << " at t = " << t;
    }
    moved = moved || g.norm() > 0.0;
  }
  EXPECT_TRUE(moved);
}

TEST(SynthBlinkMotion, BlinksOfTheirShapeAtSeededIntervals) {
  BlinkMotionOptions o;
  o.enabled = true;
  const BlinkMotion blinks(o, 5);
  EXPECT_EQ(blinks.ClosureAt(0.0), 0.0);
  EXPECT_EQ(blinks.ClosureAt(o.start_s - 1e-9), 0.0);
  const std::vector<double> onsets = blinks.OnsetsIn(0.0, 120.0);
  ASSERT_GE(onsets.size(), 120.0 / (o.max_interval_s + o.BlinkS()));
  ASSERT_LE(onsets.size(), 120.0 / o.min_interval_s + 1);
  EXPECT_GE(onsets.front(), o.start_s + o.min_interval_s);
  for (size_t k = 1; k < onsets.size(); ++k) {
    const double open = onsets[k] - onsets[k - 1] - o.BlinkS();
    EXPECT_GE(open, o.min_interval_s - 1e-9);
    EXPECT_LE(open, o.max_interval_s + 1e-9);
  }
  for (double t0 : onsets) {
    EXPECT_NEAR(blinks.ClosureAt(t0), 0.0, 1e-9);
    EXPECT_NEAR(blinks.ClosureAt(t0 + o.close_s / 2), 0.5, 1e-9);  // the smoothstep's middle
    EXPECT_EQ(blinks.ClosureAt(t0 + o.close_s + o.closed_s / 2), 1.0);
    EXPECT_NEAR(blinks.ClosureAt(t0 + o.close_s + o.closed_s + o.open_s / 2), 0.5, 1e-9);
    EXPECT_EQ(blinks.ClosureAt(t0 + o.BlinkS() + 1e-6), 0.0);
  }
  // Another seed blinks at other times; the schedule repeats after its period.
  EXPECT_NE(BlinkMotion(o, 6).OnsetsIn(0.0, 30.0), blinks.OnsetsIn(0.0, 30.0));
  for (double t : {3.0, 17.25, 42.0}) {
    EXPECT_DOUBLE_EQ(blinks.ClosureAt(t), blinks.ClosureAt(t + BlinkMotion::kPeriodS));
  }
  o.enabled = false;
  EXPECT_EQ(BlinkMotion(o, 5).ClosureAt(onsets.front() + o.close_s), 0.0);
}

TEST(SynthBlinkMotion, RefusesBadOptions) {
  BlinkMotionOptions o;
  o.min_interval_s = 6.0;  // above max_interval_s
  EXPECT_THROW(o.Check(), InputError);
  o = {};
  o.close_s = -0.1;
  try {
    o.Check();
    FAIL() << "a negative close_s was taken";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("close_s"), std::string::npos) << e.what();
  }
  o = {};
  o.open_s = 3.0;
  EXPECT_THROW(o.Check(), InputError);
}

}  // namespace
}  // namespace facecap
