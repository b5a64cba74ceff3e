// Biharmonic radial basis function interpolation with a linear polynomial (method.md §7;
// Woodward et al. 2017 §6, Eq. 5–6):
//
//   s(x) = c₁ + c₂x + c₃y + c₄z + Σᵢ aᵢ φ(|x − xᵢ|),   φ(r) = r,
//
// vector-valued (one column of a and c per output dimension), fitted by solving the symmetric
// saddle-point system [Φ − λI, P; Pᵀ, 0] [a; c] = [f; 0]. λ = 0 interpolates the centres exactly;
// λ > 0 smooths noisy values (the sign: φ = r is conditionally negative definite, see rbf.cpp).
// Any affine map is reproduced exactly.
//
// Uses: marker → model mapping from a neutral frame (centres: neutral markers in the head frame,
// mm; values: their mesh vertices, model units) and personalising a generic face (centres:
// landmark vertices of the generic face; values: the subject's landmarks).
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

namespace facecap {

struct RbfOptions {
  double lambda = 0.0;  // smoothing, ≥ 0, in the units of φ (distance)
  // Relative tolerances for the degeneracy checks (fractions of the centres' extent).
  double coincident_tolerance = 1e-9;
  double coplanar_tolerance = 1e-6;
  void Validate() const;  // throws InputError
};

struct RbfFitSummary {
  int centres = 0;
  int dimensions = 0;
  double lambda = 0.0;
  double condition_estimate = 0.0;   // 1-norm condition of the system (LU estimate)
  double max_centre_residual = 0.0;  // max |s(xᵢ) − fᵢ| after the fit
  std::string BriefReport() const;
};

class RbfMap {
 public:
  RbfMap() = default;

  // centres: 3 × N; values: D × N. Throws InputError for fewer than 4 centres, coplanar or
  // coincident centres, NaN/Inf, or mismatched counts.
  static RbfMap Fit(const Eigen::Matrix3Xd& centres, const Eigen::MatrixXd& values, const RbfOptions& options = {},
                    RbfFitSummary* summary = nullptr);

  // Builds a map from stored coefficients (after loading): weights N × D, polynomial 4 × D.
  RbfMap(Eigen::Matrix3Xd centres, Eigen::MatrixXd weights, Eigen::MatrixXd polynomial, double lambda);

  int dimensions() const { return static_cast<int>(polynomial_.cols()); }
  int centre_count() const { return static_cast<int>(centres_.cols()); }
  bool empty() const { return centres_.cols() == 0; }
  const Eigen::Matrix3Xd& centres() const { return centres_; }
  const Eigen::MatrixXd& weights() const { return weights_; }
  const Eigen::MatrixXd& polynomial() const { return polynomial_; }
  double lambda() const { return lambda_; }

  Eigen::VectorXd Evaluate(const Eigen::Vector3d& x) const;
  // Every column of `points` (3 × M) → D × M.
  Eigen::MatrixXd Evaluate(const Eigen::Matrix3Xd& points) const;
  // ∂s/∂x (D × 3) at x; at a centre the (non-differentiable) radial term of that centre is
  // taken as 0, its one-sided average.
  Eigen::MatrixXd Jacobian(const Eigen::Vector3d& x) const;

  // Mean squared second difference of s along random short segments in the centres' bounding
  // box: a roughness measure for comparing fits (lower is smoother). Fixed seed.
  double Roughness(int samples = 2000) const;

 private:
  Eigen::Matrix3Xd centres_;
  Eigen::MatrixXd weights_;     // N × D
  Eigen::MatrixXd polynomial_;  // 4 × D: rows c₁ (constant), c₂, c₃, c₄
  double lambda_ = 0.0;
};

// A fitted map with what it belongs to (docs/formats.md, "facecap.rbf").
struct RbfFile {
  RbfMap map;
  std::string face;                       // face model name ("" when not tied to one)
  std::vector<std::string> marker_names;  // one per centre ("" entries when not markers)
};

std::string FormatRbf(const RbfFile& file);
RbfFile ParseRbf(const std::string& text, const std::string& source);
void SaveRbf(const RbfFile& file, const std::filesystem::path& path);
RbfFile LoadRbf(const std::filesystem::path& path);

}  // namespace facecap
