// Expression estimation (method.md §9; Woodward et al. 2017 §10): every frame the distance of
// the current face to each preset, the nearest preset and its margin to the second nearest.
//
// Two distance spaces:
//  - kDofs (the paper's): d_i = |W (φ − b_i)|₂, W dividing each DOF by its range when
//    `normalise_dofs` is set (so the jaw's radians and the muscles' units compare; W = I is the
//    paper's own). Gaze and the blinks are left out.
//  - kMarkers (default, beyond the paper): d_i = RMS over markers of |e_j(φ) − e_j(b_i)| in mm,
//    the distance the markers can actually see. Thirteen markers leave some DOF combinations
//    unobservable (five muscles act on each brow), so two solutions that fit the markers equally
//    may sit far apart in DOF space; in marker space they coincide.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "muscle/deformer.h"
#include "muscle/presets.h"

namespace facecap {

enum class ExpressionSpace { kMarkers, kDofs };

struct ExpressionOptions {
  ExpressionSpace space = ExpressionSpace::kMarkers;
  bool normalise_dofs = true;
};

struct ExpressionEstimate {
  std::vector<double> distances;  // one per preset, in the presets' order
  int nearest = -1;
  double margin = 0.0;  // second-nearest distance − nearest distance
};

class ExpressionEstimator {
 public:
  // `deformer` is not owned and must outlive the estimator.
  ExpressionEstimator(const FaceDeformer* deformer, const ExpressionPresets& presets,
                      const ExpressionOptions& options = {});
  ExpressionEstimate Estimate(const Eigen::VectorXd& dofs) const;
  // Marker space: measure with a performer's marker model, the face's markers plus its
  // correction (ik/performer.h; (3 · markers) × DOFs), as the IK solves; empty removes it.
  void SetCorrection(const Eigen::MatrixXd& correction);
  const std::vector<std::string>& names() const { return names_; }

 private:
  Eigen::Matrix3Xd Markers(const Eigen::VectorXd& dofs) const;
  ExpressionEstimate Nearest(std::vector<double> distances) const;

  const FaceDeformer* deformer_;
  ExpressionOptions options_;
  std::vector<std::string> names_;
  std::vector<Eigen::VectorXd> presets_;
  std::vector<Eigen::Matrix3Xd> preset_markers_;
  Eigen::VectorXd weights_;
  Eigen::MatrixXd correction_;  // empty, or (3 · markers) × DOFs
};

// Writes the curves as CSV: frame, time_s, one distance column per preset (d_NAME), nearest,
// margin; a row per estimate. Throws InputError when the three lists differ in length or an
// estimate has no distance for some preset.
void WriteExpressionCurves(const std::filesystem::path& path, const std::vector<std::string>& names,
                           const std::vector<long>& frames, const std::vector<double>& times,
                           const std::vector<ExpressionEstimate>& estimates);

}  // namespace facecap
