// Seeded eye movements for the synthetic performer, so that a gaze tracker can be scored against
// exact truth. Human gaze is not smooth: the eyes hold still on a fixation, then jump (a saccade)
// to the next one. Here each fixation lasts a time drawn uniformly from [min_fixation_s,
// max_fixation_s]; its target is drawn uniformly from the box |yaw| ≤ max_yaw_deg, |pitch| ≤
// max_pitch_deg; the saccade follows the minimum-jerk profile s(u) = 10u³ − 15u⁴ + 6u⁵ along the
// straight line between the two targets (in (yaw, pitch) degrees) over max(min_saccade_s,
// amplitude / saccade_speed_deg_s), so its peak angular speed is 1.875 × the mean, at most
// 1.875 × saccade_speed_deg_s. Before start_s the eyes look straight ahead (the neutral is
// captured then), and the first fixation from start_s on is straight ahead too.
//
// The schedule is drawn once, in the constructor, for a period of 600 s from start_s and repeats
// after that. It starts and ends straight ahead, so the repetition is continuous: the last
// saccade arrives at (0, 0) exactly at the end of the period. To land there exactly, the last
// fixation before it is held for whatever time is left, which is at least min_fixation_s and may
// be longer than max_fixation_s (by at most max_fixation_s plus two saccades). Same seed → same
// motion (a stream of its own, apart from the head motion's).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace facecap {

struct GazeMotionOptions {
  bool enabled = false;
  double start_s = 1.5;  // straight ahead before this
  double max_yaw_deg = 20.0;
  double max_pitch_deg = 12.0;
  double min_fixation_s = 0.35;
  double max_fixation_s = 1.2;
  double saccade_speed_deg_s = 300.0;  // the mean angular speed of a saccade
  double min_saccade_s = 0.03;

  // Throws InputError naming the field: negative or non-finite values, bounds over 90°, fixations
  // not 0 < min_fixation_s <= max_fixation_s <= 60 s, saccade_speed_deg_s <= 0, min_saccade_s > 1 s.
  void Check() const;
};

class GazeMotion {
 public:
  // The length of the schedule, which repeats after it (seconds from start_s).
  static constexpr double kPeriodS = 600.0;

  GazeMotion(const GazeMotionOptions& options, std::uint64_t seed);

  // The gaze at time t (seconds): (yaw, pitch) in radians, the units of the face's gaze DOFs (yaw
  // > 0 toward the model's +x, pitch > 0 up: muscle/deformer.h). Zero when disabled or before
  // start_s.
  Eigen::Vector2d YawPitchAt(double t_s) const;

 private:
  // Fixation i: held at targets_[i] over [start_s, start_s + hold_s), then the saccade to
  // targets_[i + 1] over saccade_s (times from options_.start_s, within one period).
  struct Fixation {
    double start_s, hold_s, saccade_s;
  };
  GazeMotionOptions options_;
  std::vector<Fixation> fixations_;
  std::vector<Eigen::Vector2d> targets_;  // degrees (yaw, pitch); one more than fixations_, the last (0, 0)
};

// Seeded blinks (both eyes together): the lids stay open for a time drawn uniformly from
// [min_interval_s, max_interval_s], then close along a smoothstep over close_s, stay closed for
// closed_s and open over open_s (a person blinks every 2–10 s; a blink lasts 0.2–0.4 s, its
// opening slower than its closing). None before start_s (the neutral is captured open-eyed).
// Drawn for 600 s from start_s and repeated, as the gaze.
struct BlinkMotionOptions {
  bool enabled = false;
  double start_s = 1.5;
  double min_interval_s = 1.5;  // open between two blinks
  double max_interval_s = 5.0;
  double close_s = 0.08;
  double closed_s = 0.05;
  double open_s = 0.18;

  // Throws InputError naming the field: negative or non-finite values, intervals not
  // 0 < min_interval_s <= max_interval_s <= 60 s, a blink (close + closed + open) of 0 or over 2 s.
  void Check() const;
  double BlinkS() const { return close_s + closed_s + open_s; }
};

class BlinkMotion {
 public:
  static constexpr double kPeriodS = 600.0;

  BlinkMotion(const BlinkMotionOptions& options, std::uint64_t seed);

  // How far the lids are closed at time t: 0 open … 1 closed (the face's blink DOFs). Zero when
  // disabled or before start_s.
  double ClosureAt(double t_s) const;
  // The times (s) at which the blinks of [t0, t1) start closing, for scoring.
  std::vector<double> OnsetsIn(double t0_s, double t1_s) const;

 private:
  BlinkMotionOptions options_;
  std::vector<double> onsets_;  // from options_.start_s, within one period, increasing
};

}  // namespace facecap
