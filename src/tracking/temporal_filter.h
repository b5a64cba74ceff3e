// Temporal filters for 3-D marker positions (method.md §5.5):
//  - kMovingAverage: the paper's 3-frame mean (halves the variance; one frame of lag).
//  - kOneEuro: the One-Euro filter (Casiez et al. 2012): a low-pass whose cut-off rises with
//    speed, so still markers are smoothed hard and moving ones follow with little lag.
//  - kImm: an interacting-multiple-model Kalman filter per marker (Blom & Bar-Shalom 1988) with
//    two models, "still" (the position wanders by `still_noise`, no velocity) and "moving"
//    (constant velocity, white-noise acceleration `process_noise`), and the probability of each
//    updated from how well it predicted every frame. A still marker is averaged over many
//    frames; a moving one is followed at its own velocity, without the lag of a low-pass such as
//    One-Euro (its time constant times the speed); and a marker that stops is known to have
//    stopped within a few frames, without the overshoot of a single constant-velocity filter.
//    Each marker's measurement noise is its own along each axis, measured over the neutral
//    capture (SetMeasurementNoise): depth, and a sticker seen obliquely, count for less. The
//    default: on seven synthetic performances with head motion it took the marker error from
//    0.46–0.51 to 0.34–0.40 mm and the still jitter from 0.11–0.21 to 0.08–0.17 mm against
//    One-Euro (docs/accuracy.md).
//  - kNone.
// A lost sample (NaN) is not filtered in; the filter restarts when the marker comes back.
#pragma once

#include <Eigen/Core>
#include <array>
#include <deque>
#include <string>
#include <vector>

namespace facecap {

enum class FilterKind { kNone, kMovingAverage, kOneEuro, kImm };
// "none", "mean", "one-euro", "imm"; ParseFilterKind throws InputError naming the choices.
const char* FilterKindName(FilterKind kind);
FilterKind ParseFilterKind(const std::string& name);

struct FilterOptions {
  FilterKind kind = FilterKind::kImm;
  int window = 3;              // moving average
  double min_cutoff_hz = 1.0;  // One-Euro f_c,min
  double beta = 0.02;          // One-Euro speed coefficient (per mm/s)
  double derivative_cutoff_hz = 1.0;
  double process_noise = 100.0;       // IMM moving model: acceleration spectral density, mm²/s³
  double still_noise = 0.05;          // IMM still model: position random walk, mm²/s
  double switch_rate_hz = 1.0;        // IMM: expected changes between still and moving per second
  double measurement_noise_mm = 0.3;  // IMM: per-axis σ of a marker without a measured one
  // IMM: the neutral capture's spread times this is each marker's σ. The capture is short, and
  // a sticker's noise changes with the expression and the head's pose (measured over the still
  // stretches of a performance: up to 4× the capture's along depth, the forehead's 0.034 →
  // 0.136 mm once the expression moves it out of the head-frame fit).
  double noise_scale = 2.0;
  // IMM: a sample whose normalised innovation squared exceeds this under both models has its
  // noise inflated by the excess (a robust update; χ² with 3 degrees of freedom is above 16.3
  // one time in a thousand).
  double outlier_gate = 60.0;
  void Validate() const;
};

class MarkerFilter {
 public:
  MarkerFilter(int markers, const FilterOptions& options);
  // positions: 3 × markers, NaN columns for lost markers; dt in seconds (> 0).
  Eigen::Matrix3Xd Filter(const Eigen::Matrix3Xd& positions, double dt);
  void Reset();
  // IMM: each marker's noise, 3 × markers, the RMS in mm along each axis of the frame the
  // positions are given in (the neutral capture's spread), times options.noise_scale, at least a
  // tenth of options.measurement_noise_mm. A value < 0 or not finite keeps
  // options.measurement_noise_mm for that axis. The other filters ignore it. The noise stays
  // fixed along these axes: a head turned far from where it was at the capture brings some of
  // the cameras' depth noise into its sideways axis (noise_scale covers it).
  void SetMeasurementNoise(const Eigen::Matrix3Xd& axis_rms_mm);

 private:
  struct State {
    bool primed = false;
    Eigen::Vector3d x = Eigen::Vector3d::Zero();
    Eigen::Vector3d dx = Eigen::Vector3d::Zero();
    std::deque<Eigen::Vector3d> window;
    // IMM: per model (0 still, 1 moving) the state (rows position and velocity, a column per
    // axis) with a 2×2 covariance per axis, and the model's probability.
    struct Model {
      Eigen::Matrix<double, 2, 3> x = Eigen::Matrix<double, 2, 3>::Zero();
      std::array<Eigen::Matrix2d, 3> cov{};
    };
    std::array<Model, 2> models{};
    std::array<double, 2> probability{0.5, 0.5};
  };
  Eigen::Vector3d ImmStep(const Eigen::Vector3d& r, const Eigen::Vector3d& p, double dt, State* s) const;

  FilterOptions options_;
  std::vector<State> states_;
  Eigen::Matrix3Xd noise_var_;  // IMM measurement variance per marker and axis, mm²
};

}  // namespace facecap
