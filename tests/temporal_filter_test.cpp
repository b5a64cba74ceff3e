// The temporal filters (tracking/temporal_filter.h): moving average, One-Euro and the IMM.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "tracking/temporal_filter.h"
#include "util/error.h"

namespace facecap {
namespace {

TEST(TemporalFilter, MovingAverageHalvesVarianceAndOneEuroSmoothsStillMarkers) {
  std::mt19937 rng(8);
  std::normal_distribution<double> n(0.0, 1.0);
  for (FilterKind kind : {FilterKind::kMovingAverage, FilterKind::kOneEuro}) {
    FilterOptions o;
    o.kind = kind;
    MarkerFilter f(1, o);
    double raw = 0.0, filtered = 0.0;
    const int frames = 4000;
    for (int i = 0; i < frames; ++i) {
      Eigen::Matrix3Xd p(3, 1);
      p << n(rng), n(rng), n(rng);
      const Eigen::Matrix3Xd q = f.Filter(p, 1.0 / 60.0);
      if (i > 10) {
        raw += p.squaredNorm();
        filtered += q.squaredNorm();
      }
    }
    EXPECT_LT(filtered / raw, kind == FilterKind::kMovingAverage ? 0.40 : 0.2);
  }
  // A lost sample passes through as NaN and restarts the filter.
  MarkerFilter f(1, FilterOptions{});
  Eigen::Matrix3Xd lost = Eigen::Matrix3Xd::Constant(3, 1, std::nan(""));
  EXPECT_FALSE(f.Filter(lost, 0.016).allFinite());
  Eigen::Matrix3Xd back(3, 1);
  back << 5, 5, 5;
  EXPECT_TRUE(f.Filter(back, 0.016).isApprox(back));
}

// One marker through still → a steady 20 mm/s move along x → still, with white noise of σ
// 0.3 mm per axis, 30 frames a second: the error of the filtered position against the truth,
// RMS over the still stretch after `settle` seconds, and the mean along x over the last half of
// the move (the lag).
struct FilterRun {
  double still_rms = 0.0, raw_still_rms = 0.0, lag = 0.0, after_stop_rms = 0.0, after_stop_max = 0.0;
};
FilterRun RunStillMoveStill(const FilterOptions& options, const Eigen::Vector3d& noise_told) {
  std::mt19937 rng(21);
  std::normal_distribution<double> n(0.0, 0.3);
  MarkerFilter f(1, options);
  f.SetMeasurementNoise(noise_told);
  const double dt = 1.0 / 30.0;
  FilterRun run;
  double still_se = 0.0, raw_se = 0.0, lag = 0.0, stop_se = 0.0;
  int still_n = 0, lag_n = 0, stop_n = 0;
  for (int i = 0; i < 150; ++i) {
    const double t = i * dt;  // still 0–2 s, moving 2–3 s, still 3–5 s
    const double x = t < 2.0 ? 0.0 : t < 3.0 ? 20.0 * (t - 2.0) : 20.0;
    const Eigen::Vector3d truth(x, 0.0, 0.0);
    Eigen::Matrix3Xd p(3, 1);
    p.col(0) = truth + Eigen::Vector3d(n(rng), n(rng), n(rng));
    const Eigen::Vector3d e = f.Filter(p, dt).col(0) - truth;
    if (t >= 1.0 && t < 2.0) {
      still_se += e.squaredNorm();
      raw_se += (p.col(0) - truth).squaredNorm();
      ++still_n;
    } else if (t >= 2.5 && t < 3.0) {
      lag += -e.x();
      ++lag_n;
    } else if (t >= 3.25) {
      stop_se += e.squaredNorm();
      ++stop_n;
      run.after_stop_max = std::max(run.after_stop_max, e.norm());
    }
  }
  run.still_rms = std::sqrt(still_se / still_n);
  run.raw_still_rms = std::sqrt(raw_se / still_n);
  run.lag = lag / lag_n;
  run.after_stop_rms = std::sqrt(stop_se / stop_n);
  return run;
}

TEST(TemporalFilter, ImmRestartsAtTheSampleAfterALoss) {
  FilterOptions imm;
  imm.kind = FilterKind::kImm;
  MarkerFilter f(1, imm);
  Eigen::Matrix3Xd p(3, 1);
  for (int i = 0; i < 20; ++i) {  // moving at 30 mm/s: the filter has a velocity
    p << i * 1.0, 0.0, 0.0;
    f.Filter(p, 1.0 / 30.0);
  }
  EXPECT_FALSE(f.Filter(Eigen::Matrix3Xd::Constant(3, 1, std::nan("")), 1.0 / 30.0).allFinite());
  p << -40.0, 7.0, 3.0;  // back somewhere else
  EXPECT_TRUE(f.Filter(p, 1.0 / 30.0).isApprox(p)) << "no velocity or position carried over the loss";
  p << -40.0, 7.0, 3.0;
  EXPECT_LT((f.Filter(p, 1.0 / 30.0) - p).norm(), 0.05);
}

TEST(TemporalFilter, ImmLetsASampleNeitherModelExpectsCountForLess) {
  // A still marker (σ 0.3 mm) whose sample jumps 6 mm for one frame, as a sticker's centroid
  // does under the edge of a passing hand: with the gate the estimate moves a fraction as far.
  const auto jump_seen = [](double gate) {
    FilterOptions imm;
    imm.kind = FilterKind::kImm;
    imm.noise_scale = 1.0;
    imm.outlier_gate = gate;
    MarkerFilter f(1, imm);
    f.SetMeasurementNoise(Eigen::Vector3d::Constant(0.3));
    std::mt19937 rng(3);
    std::normal_distribution<double> n(0.0, 0.3);
    Eigen::Matrix3Xd p(3, 1);
    for (int i = 0; i < 60; ++i) {
      p << n(rng), n(rng), n(rng);
      f.Filter(p, 1.0 / 30.0);
    }
    p << 6.0, 0.0, 0.0;
    return f.Filter(p, 1.0 / 30.0)(0, 0);
  };
  const double gated = jump_seen(FilterOptions{}.outlier_gate), ungated = jump_seen(1e12);
  EXPECT_GT(ungated, 1.0);
  EXPECT_LT(gated, 0.5 * ungated);
  EXPECT_GT(gated, 0.0) << "counts for less, not for nothing";
}

TEST(TemporalFilter, ImmFollowsASteadyMoveWithoutTheLagOfOneEuroAndSettlesWhenItStops) {
  FilterOptions imm;
  imm.kind = FilterKind::kImm;
  imm.noise_scale = 1.0;
  const FilterRun i = RunStillMoveStill(imm, Eigen::Vector3d::Constant(0.3));
  FilterOptions one_euro;
  one_euro.kind = FilterKind::kOneEuro;
  const FilterRun o = RunStillMoveStill(one_euro, Eigen::Vector3d::Constant(0.3));
  // Still: smoothed at least as hard as One-Euro.
  EXPECT_LT(i.still_rms, 0.5 * i.raw_still_rms);
  EXPECT_LT(i.still_rms, 1.1 * o.still_rms);
  // Moving at 20 mm/s: One-Euro trails by its time constant times the speed; the IMM follows.
  EXPECT_GT(o.lag, 1.0);
  EXPECT_LT(std::abs(i.lag), 0.25 * o.lag);
  // Stopped: from a quarter second on, no overshoot left.
  EXPECT_LT(i.after_stop_max, 0.6);
  EXPECT_LT(i.after_stop_rms, 0.45 * i.raw_still_rms);
}

TEST(TemporalFilter, ImmTakesEachAxisNoiseFromTheNeutralCapture) {
  // Told the noise is 0.05 mm on every axis, the filter smooths less than when told the true 0.3
  // mm (it trusts the samples more), and a bad value (0, NaN, < 0) falls back to measurement_noise_mm.
  FilterOptions imm;
  imm.kind = FilterKind::kImm;
  imm.noise_scale = 1.0;
  const FilterRun trusting = RunStillMoveStill(imm, Eigen::Vector3d::Constant(0.05));
  const FilterRun told = RunStillMoveStill(imm, Eigen::Vector3d::Constant(0.3));
  EXPECT_GT(trusting.still_rms, 2.0 * told.still_rms);
  const FilterRun fallback =
      RunStillMoveStill(imm, Eigen::Vector3d(std::numeric_limits<double>::infinity(), std::nan(""), -1.0));
  EXPECT_NEAR(fallback.still_rms, told.still_rms, 1e-9) << "measurement_noise_mm is 0.3";
  // Each marker and each axis has its own: two markers of the same true noise (0.3 mm), one
  // told 0.05 mm, and a marker noisy along z only (0.1, 0.1, 0.6 mm) told so or told 0.1 mm.
  {
    std::mt19937 rng(5);
    std::normal_distribution<double> n(0.0, 1.0);
    MarkerFilter two(2, imm);
    two.SetMeasurementNoise((Eigen::Matrix3Xd(3, 2) << 0.05, 0.3, 0.05, 0.3, 0.05, 0.3).finished());
    MarkerFilter depth_told(1, imm), depth_untold(1, imm);
    depth_told.SetMeasurementNoise(Eigen::Vector3d(0.1, 0.1, 0.6));
    depth_untold.SetMeasurementNoise(Eigen::Vector3d(0.1, 0.1, 0.1));
    Eigen::Vector2d se = Eigen::Vector2d::Zero();
    Eigen::Vector3d se_told = Eigen::Vector3d::Zero(), se_untold = Eigen::Vector3d::Zero();
    for (int i = 0; i < 300; ++i) {
      Eigen::Matrix3Xd p(3, 2);
      for (int k = 0; k < 6; ++k) p(k % 3, k / 3) = 0.3 * n(rng);
      const Eigen::Matrix3Xd q = two.Filter(p, 1.0 / 30.0);
      Eigen::Matrix3Xd d(3, 1);
      d << 0.1 * n(rng), 0.1 * n(rng), 0.6 * n(rng);
      const Eigen::Vector3d a = depth_told.Filter(d, 1.0 / 30.0).col(0), b = depth_untold.Filter(d, 1.0 / 30.0).col(0);
      if (i < 30) continue;
      se += q.colwise().squaredNorm().transpose();
      se_told += a.cwiseAbs2();
      se_untold += b.cwiseAbs2();
    }
    EXPECT_GT(se[0], 2.0 * se[1]) << "marker 0 was told it is cleaner: it is smoothed less";
    EXPECT_LT(se_told.z(), 0.6 * se_untold.z()) << "the noisy axis, known as such, is smoothed more";
  }
  MarkerFilter f(2, imm);
  EXPECT_THROW(f.SetMeasurementNoise(Eigen::Matrix3Xd::Constant(3, 3, 0.3)), InputError);
  FilterOptions bad = imm;
  bad.process_noise = 0.0;
  EXPECT_THROW(bad.Validate(), InputError);
  bad = imm;
  bad.noise_scale = std::nan("");
  try {
    bad.Validate();
    ADD_FAILURE() << "a NaN noise scale was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("IMM noise scale must be finite"), std::string::npos) << e.what();
  }
  EXPECT_EQ(ParseFilterKind("imm"), FilterKind::kImm);
  EXPECT_THROW(ParseFilterKind("kalman"), InputError);
}

}  // namespace
}  // namespace facecap
