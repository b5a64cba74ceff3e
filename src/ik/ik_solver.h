// Muscle inverse kinematics (method.md §8; Woodward et al. 2017 §7, Alg. 2): find the DOFs φ
// whose forward model puts each marker's bound vertex e_j on its goal g_j (model units).
//
// Two solvers share the bindings:
//  - kJacobianTranspose: the paper's Algorithm 2, kept as the reference. Per iteration, per
//    marker j, per DOF k of j: Δe = β_j (g_j − e_j); Δφ_k = J_kᵀ Δe with the paper's columns
//    (o_k − e_j linear, c_k − e_j ellipsoid, w·a × (e_j − r) jaw); φ_k ← clamp(φ_k + Δφ_k);
//    then e_j is re-evaluated. β_j defaults to 1/Σ_k |J_k|² (each step then moves e toward g).
//  - kDampedLeastSquares (beyond the paper): min Σ_j |e_j(φ) − g_j|² + λ_t |φ − φ_prev|² +
//    λ_r |φ|² within the DOF bounds, by projected Levenberg–Marquardt on the exact Jacobian of
//    the forward model (FaceDeformer::VertexJacobian).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "muscle/deformer.h"

namespace facecap {

// The first of marker j's three rows (x, y, z) in a stacked residual, Jacobian or correction.
inline Eigen::Index XyzRow(int j) { return 3 * static_cast<Eigen::Index>(j); }

// A marker bound to its end-effector vertex, with the DOFs that can move that vertex.
struct MarkerBinding {
  std::string name;
  int vertex = -1;
  MarkerRole role = MarkerRole::kExpression;
  std::vector<int> dofs;
};

// Binds each marker to its vertex and finds its DOF set (muscles whose zone can hold the
// vertex, and the jaw where the jaw weight is > 0; never a blink, which like the gaze comes from
// the images). Throws InputError for a bad vertex.
std::vector<MarkerBinding> BindMarkers(const FaceDeformer& deformer, const std::vector<MarkerSpec>& markers);

// A Gaussian prior on the DOFs, (φ − mean)ᵀ P (φ − mean) added to the cost in model units²
// (damped least squares only): which combinations of DOFs a face plausibly makes
// (ik/performer.h PresetPrior). Rows and columns of DOFs it does not constrain are zero.
struct DofPrior {
  Eigen::VectorXd mean;
  Eigen::MatrixXd precision;  // symmetric, positive semi-definite, DOFs × DOFs
};

enum class IkMethod { kJacobianTranspose, kDampedLeastSquares };
std::string_view IkMethodName(IkMethod method);

struct IkOptions {
  IkMethod method = IkMethod::kDampedLeastSquares;
  int max_iterations = 30;         // the transpose method is usually given 200
  double tolerance = 1e-9;         // stop when the RMS marker residual (model units) is below
  double step_tolerance = 1e-13;   // stop when a step changes φ by less (relative to bounds)
  double beta = 0.0;               // transpose gain; ≤ 0 picks 1/Σ|J_k|² per marker
  double lambda_temporal = 0.0;    // λ_t, weight of |φ − φ_prev|²
  double lambda_regularise = 0.0;  // λ_r, weight of |φ|²
  // Cost of each muscle at its full range, in mm² of marker residual: Σ_m λ_m (φ_m / range_m)²
  // (damped least squares only). 0: none.
  double muscle_prior_mm2 = 0.0;
  // A prior over DOF combinations (replaces muscle_prior_mm2 where given); null: none.
  std::shared_ptr<const DofPrior> prior;
  double initial_damping = 1e-6;  // Levenberg–Marquardt μ, relative to diag(JᵀJ)
  void Validate() const;          // throws InputError
};

// Why a solve stopped.
enum class IkTermination {
  kNotRun,             // no solve yet
  kNoUsableMarker,     // every marker lost or NaN: the DOFs are kept
  kNoDofMoves,         // no DOF moves the used markers
  kResidualTolerance,  // the residual fell below the tolerance
  kProjectedGradient,  // the projected gradient is zero: optimal within the bounds
  kNoDecrease,         // no step decreases the cost any more (numerical precision)
  kStepTolerance,      // the step fell below the tolerance
  kIterationCap,       // the iteration cap was reached
};
// One line saying what the outcome means, for reports and logs.
const char* IkTerminationMessage(IkTermination termination);

struct IkSummary {
  IkMethod method = IkMethod::kDampedLeastSquares;
  int iterations = 0;
  int markers_used = 0;
  double initial_residual = 0.0;  // RMS over used markers, model units
  double residual = 0.0;          // RMS over used markers, model units
  double residual_mm = 0.0;
  double max_marker_residual = 0.0;
  IkTermination termination = IkTermination::kNotRun;
  double time_us = 0.0;
  std::string BriefReport() const;
};

// Which DOFs the markers observe at a DOF state: a DOF no marker's vertex can feel, and every
// blink (never solved from the markers), is unobserved; DOFs in the null space of the marker
// Jacobian (several muscles moving markers alike, e.g. the five acting on each brow) are
// ambiguous: only combinations are recovered.
struct Observability {
  int rank = 0;
  std::vector<int> unobserved;
  std::vector<int> ambiguous;
  Eigen::VectorXd singular_values;
  // Pairs of observed DOFs whose marker motions over their full ranges point nearly the same way
  // (|cosine| ≥ `alike_cosine` of Analyse): the markers can hardly tell them apart, so the solve
  // recovers their combination; most alike first.
  struct AlikePair {
    int a = -1, b = -1;
    double cosine = 0.0;
  };
  std::vector<AlikePair> alike;
};

class IkSolver {
 public:
  // `deformer` is not owned and must outlive the solver.
  IkSolver(const FaceDeformer* deformer, std::vector<MarkerBinding> bindings);

  const std::vector<MarkerBinding>& bindings() const { return bindings_; }
  const FaceDeformer& deformer() const { return *deformer_; }

  // goals: 3 × markers (model units). `valid[j]` false (a lost marker) or a NaN goal skips
  // marker j. `previous` is the warm start and the temporal term's φ_prev. DOFs no used marker
  // can move keep their previous value. With no usable marker `dofs` = previous.
  IkSummary Solve(const Eigen::Matrix3Xd& goals, const std::vector<bool>& valid, const Eigen::VectorXd& previous,
                  const IkOptions& options, Eigen::VectorXd* dofs) const;

  // Marker positions (3 × markers) of the forward model at `dofs`, with the correction.
  Eigen::Matrix3Xd MarkerPositions(const Eigen::VectorXd& dofs) const;

  // A performer's linear correction of the marker model (ik/performer.h): (3 · markers) × DOFs,
  // model units per DOF unit, about the neutral DOFs; an empty (or zero) matrix removes it. Throws
  // InputError for another size or a value that is not finite.
  void SetCorrection(const Eigen::MatrixXd& correction);
  const Eigen::MatrixXd& correction() const { return correction_; }

  // ∂(marker positions)/∂dofs, (3 · markers) × DOFs, with the correction.
  Eigen::MatrixXd MarkerJacobian(const Eigen::VectorXd& dofs) const;

  Observability Analyse(const Eigen::VectorXd& dofs, double relative_tolerance = 1e-7,
                        double alike_cosine = 0.95) const;

 private:
  IkSummary SolveTranspose(const Eigen::Matrix3Xd& goals, const std::vector<int>& used, const IkOptions& options,
                           Eigen::VectorXd* dofs) const;
  IkSummary SolveDampedLeastSquares(const Eigen::Matrix3Xd& goals, const std::vector<int>& used,
                                    const Eigen::VectorXd& previous, const IkOptions& options,
                                    Eigen::VectorXd* dofs) const;
  // The DOFs the used markers can move (through their DOF sets or the correction), ascending;
  // never a blink.
  std::vector<int> ActiveDofs(const std::vector<int>& used, Eigen::Index dof_count) const;
  // The muscle prior per DOF (0 for the jaw, the gaze, and all with a DOF prior), model units² per DOF unit².
  Eigen::VectorXd MusclePriorWeights(const IkOptions& options, Eigen::Index dof_count) const;
  double Residual(const Eigen::Matrix3Xd& goals, const std::vector<int>& used, const Eigen::VectorXd& dofs,
                  double* max_residual = nullptr) const;

  // Marker j's model position: the forward model at its vertex plus the correction.
  Eigen::Vector3d Marker(const Eigen::VectorXd& dofs, int j) const;

  const FaceDeformer* deformer_;
  std::vector<MarkerBinding> bindings_;
  Eigen::VectorXd lower_, upper_, neutral_;
  std::vector<bool> from_images_;  // per DOF: a blink or the gaze, which the IK never solves
  Eigen::MatrixXd correction_;     // empty, or (3 · markers) × DOFs
};

}  // namespace facecap
