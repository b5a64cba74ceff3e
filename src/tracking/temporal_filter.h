// Temporal filters for 3-D marker positions (method.md §5.5):
//  - kMovingAverage: the paper's 3-frame mean (halves the variance; one frame of lag).
//  - kOneEuro: the One-Euro filter (Casiez et al. 2012): a low-pass whose cut-off rises with
//    speed, so still markers are smoothed hard and moving ones follow with little lag.
//  - kNone.
// A lost sample (NaN) is not filtered in; the filter restarts when the marker comes back.
#pragma once

#include <Eigen/Core>
#include <deque>
#include <vector>

namespace facecap {

enum class FilterKind { kNone, kMovingAverage, kOneEuro };

struct FilterOptions {
  FilterKind kind = FilterKind::kOneEuro;
  int window = 3;              // moving average
  double min_cutoff_hz = 1.0;  // One-Euro f_c,min
  double beta = 0.02;          // One-Euro speed coefficient (per mm/s)
  double derivative_cutoff_hz = 1.0;
  void Validate() const;
};

class MarkerFilter {
 public:
  MarkerFilter(int markers, const FilterOptions& options);
  // positions: 3 × markers, NaN columns for lost markers; dt in seconds (> 0).
  Eigen::Matrix3Xd Filter(const Eigen::Matrix3Xd& positions, double dt);
  void Reset();

 private:
  struct State {
    bool primed = false;
    Eigen::Vector3d x = Eigen::Vector3d::Zero();
    Eigen::Vector3d dx = Eigen::Vector3d::Zero();
    std::deque<Eigen::Vector3d> window;
  };
  FilterOptions options_;
  std::vector<State> states_;
};

}  // namespace facecap
