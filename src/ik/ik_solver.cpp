#include "ik/ik_solver.h"

#include <Eigen/Cholesky>
#include <Eigen/SVD>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "util/error.h"

namespace facecap {
namespace {

bool GoalUsable(const Eigen::Matrix3Xd& goals, const std::vector<bool>& valid, int j) {
  return (valid.empty() || valid[j]) && goals.col(j).allFinite();
}

// Scratch space of one damped least-squares solve, reused by every iteration (sized on first use).
struct DlsWorkspace {
  Eigen::MatrixXd h;        // the normal matrix JᵀJ with the priors' curvature
  Eigen::VectorXd g;        // the gradient Jᵀr with the priors'
  std::vector<bool> free;   // per active DOF: not held at a bound this step
  Eigen::MatrixXd a;        // h damped, the held DOFs' rows and columns replaced by the identity's
  Eigen::VectorXd rhs;      // −g, zero for the held DOFs
  Eigen::VectorXd trial;    // the trial DOFs
  Eigen::VectorXd saved_r;  // the residual before a trial's evaluation
};

// The normal equations at `dofs` over the active DOFs: h = JᵀJ and g = Jᵀr plus the temporal,
// regularisation, muscle (lm) and DOF prior terms.
void AssembleNormalEquations(const Eigen::MatrixXd& jac, const Eigen::VectorXd& r, const std::vector<int>& active,
                             const Eigen::VectorXd& dofs, const Eigen::VectorXd& previous, const Eigen::VectorXd& lm,
                             double lt, double lr, const DofPrior* prior, Eigen::MatrixXd* h, Eigen::VectorXd* g) {
  const int n = static_cast<int>(active.size());
  h->noalias() = jac.transpose() * jac;
  g->noalias() = jac.transpose() * r;
  for (int c = 0; c < n; ++c) {
    const int k = active[c];
    (*h)(c, c) += lt + lr + lm[k];
    (*g)[c] += lt * (dofs[k] - previous[k]) + (lr + lm[k]) * dofs[k];
  }
  if (prior != nullptr) {
    for (int a = 0; a < n; ++a) {
      for (int b = 0; b < n; ++b) {
        const double p = prior->precision(active[a], active[b]);
        (*h)(a, b) += p;
        (*g)[a] += p * (dofs[active[b]] - prior->mean[active[b]]);
      }
    }
  }
}

// Projection: a DOF at a bound whose gradient pushes it outward is held fixed this step
// (`free` false). Returns the largest free gradient component times its DOF's range.
double HoldDofsAtBounds(const Eigen::VectorXd& dofs, const std::vector<int>& active, const Eigen::VectorXd& g,
                        const Eigen::VectorXd& lower, const Eigen::VectorXd& upper, const Eigen::VectorXd& range,
                        std::vector<bool>* free) {
  const int n = static_cast<int>(active.size());
  free->assign(static_cast<size_t>(n), true);
  for (int c = 0; c < n; ++c) {
    const int k = active[c];
    const double x = dofs[k];
    if ((x <= lower[k] && g[c] > 0.0) || (x >= upper[k] && g[c] < 0.0)) (*free)[c] = false;
  }
  double projected_gradient = 0.0;
  for (int c = 0; c < n; ++c) {
    if ((*free)[c]) projected_gradient = std::max(projected_gradient, std::abs(g[c]) * range[c]);
  }
  return projected_gradient;
}

// The Levenberg–Marquardt step from `dofs` with damping `mu` on ws->h, ws->g, the held DOFs
// fixed, clamped into the bounds: the trial DOFs in ws->trial.
void DampedTrial(const std::vector<int>& active, const Eigen::VectorXd& dofs, double mu, const Eigen::VectorXd& lower,
                 const Eigen::VectorXd& upper, DlsWorkspace* ws) {
  const int n = static_cast<int>(active.size());
  const Eigen::MatrixXd& h = ws->h;
  const std::vector<bool>& free = ws->free;
  Eigen::MatrixXd& a = ws->a;
  a = h;
  const double diag_scale = std::max(h.diagonal().maxCoeff(), 1e-30);
  for (int c = 0; c < n; ++c) {
    a(c, c) += mu * std::max(h(c, c), 1e-9 * diag_scale);
    if (!free[c]) {
      a.row(c).setZero();
      a.col(c).setZero();
      a(c, c) = 1.0;
    }
  }
  Eigen::VectorXd& rhs = ws->rhs;
  rhs = -ws->g;
  for (int c = 0; c < n; ++c) {
    if (!free[c]) rhs[c] = 0.0;
  }
  const Eigen::VectorXd delta = a.ldlt().solve(rhs);
  Eigen::VectorXd& trial = ws->trial;
  trial = dofs;
  for (int c = 0; c < n; ++c) {
    const int k = active[c];
    trial[k] = std::clamp(trial[k] + delta[c], lower[k], upper[k]);
  }
}

}  // namespace

std::string_view IkMethodName(IkMethod method) {
  return method == IkMethod::kJacobianTranspose ? "jacobian-transpose" : "damped-least-squares";
}

std::vector<MarkerBinding> BindMarkers(const FaceDeformer& deformer, const std::vector<MarkerSpec>& markers) {
  const std::vector<Dof> info = deformer.face().Dofs();
  std::vector<MarkerBinding> out;
  for (const MarkerSpec& m : markers) {
    if (m.vertex < 0 || m.vertex >= deformer.face().VertexCount()) {
      throw InputError("marker '" + m.name + "': vertex " + std::to_string(m.vertex) + " is not on the face");
    }
    // The blinks and the gaze come from the images: the IK never solves them, even for a sticker
    // a lid moves (its motion is then part of the model's marker position).
    std::vector<int> dofs = deformer.VertexDofs(m.vertex);
    std::erase_if(dofs, [&](int k) {
      return info[static_cast<size_t>(k)].type == DofType::kLid || info[static_cast<size_t>(k)].type == DofType::kGaze;
    });
    out.push_back({m.name, m.vertex, m.role, std::move(dofs)});
  }
  return out;
}

void IkOptions::Validate() const {
  auto fail = [](const std::string& what) { throw InputError("IK options: " + what); };
  if (max_iterations < 1) fail("max_iterations must be >= 1");
  if (!(tolerance >= 0.0 && std::isfinite(tolerance))) fail("tolerance must be >= 0");
  if (!(step_tolerance >= 0.0)) fail("step_tolerance must be >= 0");
  if (!std::isfinite(beta)) fail("beta must be finite");
  if (!(lambda_temporal >= 0.0 && std::isfinite(lambda_temporal))) fail("lambda_temporal must be >= 0");
  if (!(lambda_regularise >= 0.0 && std::isfinite(lambda_regularise))) fail("lambda_regularise must be >= 0");
  if (!(muscle_prior_mm2 >= 0.0 && std::isfinite(muscle_prior_mm2))) fail("muscle_prior_mm2 must be >= 0");
  if (prior && (prior->precision.rows() != prior->mean.size() || prior->precision.cols() != prior->mean.size() ||
                !prior->precision.allFinite() || !prior->mean.allFinite())) {
    fail("the DOF prior's mean and precision must be finite and of one size");
  }
  if (!(initial_damping > 0.0 && std::isfinite(initial_damping))) fail("initial_damping must be > 0");
}

const char* IkTerminationMessage(IkTermination termination) {
  switch (termination) {
    case IkTermination::kNotRun:
      return "not run";
    case IkTermination::kNoUsableMarker:
      return "no usable marker (all lost or NaN); DOFs kept";
    case IkTermination::kNoDofMoves:
      return "no DOF moves the used markers";
    case IkTermination::kResidualTolerance:
      return "residual below tolerance";
    case IkTermination::kProjectedGradient:
      return "projected gradient zero (optimal within bounds)";
    case IkTermination::kNoDecrease:
      return "no further decrease (converged to numerical precision)";
    case IkTermination::kStepTolerance:
      return "step below tolerance";
    case IkTermination::kIterationCap:
      return "iteration cap";
  }
  return "unknown";
}

std::string IkSummary::BriefReport() const {
  std::ostringstream out;
  out << IkMethodName(method) << ": " << iterations << " iterations, " << markers_used << " markers, RMS residual "
      << initial_residual << " -> " << residual << " (" << residual_mm << " mm), max " << max_marker_residual << ", "
      << IkTerminationMessage(termination) << ", " << time_us << " us";
  return out.str();
}

IkSolver::IkSolver(const FaceDeformer* deformer, std::vector<MarkerBinding> bindings)
    : deformer_(deformer), bindings_(std::move(bindings)) {
  const std::vector<Dof> dofs = deformer_->face().Dofs();
  lower_.resize(static_cast<Eigen::Index>(dofs.size()));
  upper_.resize(static_cast<Eigen::Index>(dofs.size()));
  from_images_.assign(dofs.size(), false);
  for (size_t i = 0; i < dofs.size(); ++i) {
    lower_[static_cast<Eigen::Index>(i)] = dofs[i].min;
    upper_[static_cast<Eigen::Index>(i)] = dofs[i].max;
    from_images_[i] = dofs[i].type == DofType::kLid || dofs[i].type == DofType::kGaze;
  }
  neutral_ = deformer_->face().NeutralDofs();
}

void IkSolver::SetCorrection(const Eigen::MatrixXd& correction) {
  if (correction.size() == 0) {
    correction_.resize(0, 0);
    return;
  }
  const auto rows = static_cast<Eigen::Index>(3 * bindings_.size());
  if (correction.rows() != rows || correction.cols() != neutral_.size()) {
    throw InputError("IK: a marker correction of " + std::to_string(correction.rows()) + " × " +
                     std::to_string(correction.cols()) + " for " + std::to_string(bindings_.size()) + " markers and " +
                     std::to_string(neutral_.size()) + " DOFs");
  }
  if (!correction.allFinite()) throw InputError("IK: the marker correction holds a value that is not finite");
  // A zero correction (a performer the face explains) is none: the solve skips its products.
  if (correction.isZero(0.0)) {
    correction_.resize(0, 0);
    return;
  }
  correction_ = correction;
}

Eigen::Vector3d IkSolver::Marker(const Eigen::VectorXd& dofs, int j) const {
  Eigen::Vector3d p = deformer_->DeformVertex(dofs, bindings_[j].vertex);
  if (correction_.size() != 0) p += correction_.middleRows(XyzRow(j), 3) * (dofs - neutral_);
  return p;
}

Eigen::Matrix3Xd IkSolver::MarkerPositions(const Eigen::VectorXd& dofs) const {
  Eigen::Matrix3Xd out(3, static_cast<Eigen::Index>(bindings_.size()));
  for (size_t j = 0; j < bindings_.size(); ++j) {
    out.col(static_cast<Eigen::Index>(j)) = Marker(dofs, static_cast<int>(j));
  }
  return out;
}

double IkSolver::Residual(const Eigen::Matrix3Xd& goals, const std::vector<int>& used, const Eigen::VectorXd& dofs,
                          double* max_residual) const {
  double sum = 0.0, worst = 0.0;
  for (int j : used) {
    const double r = (Marker(dofs, j) - goals.col(j)).norm();
    sum += r * r;
    worst = std::max(worst, r);
  }
  if (max_residual) *max_residual = worst;
  return used.empty() ? 0.0 : std::sqrt(sum / static_cast<double>(used.size()));
}

IkSummary IkSolver::Solve(const Eigen::Matrix3Xd& goals, const std::vector<bool>& valid,
                          const Eigen::VectorXd& previous, const IkOptions& options, Eigen::VectorXd* dofs) const {
  options.Validate();
  const auto start = std::chrono::steady_clock::now();
  const FaceModel& face = deformer_->face();
  if (goals.cols() != static_cast<Eigen::Index>(bindings_.size())) {
    throw InputError("IK: " + std::to_string(goals.cols()) + " goals for " + std::to_string(bindings_.size()) +
                     " markers");
  }
  if (!valid.empty() && valid.size() != bindings_.size()) {
    throw InputError("IK: the valid flags do not match the markers");
  }
  if (previous.size() != face.DofCount() || !previous.allFinite()) {
    throw InputError("IK: the previous DOF vector must have " + std::to_string(face.DofCount()) + " finite values");
  }
  std::vector<int> used;
  for (int j = 0; j < static_cast<int>(bindings_.size()); ++j) {
    if (GoalUsable(goals, valid, j)) used.push_back(j);
  }
  *dofs = face.ClampDofs(previous);
  IkSummary summary;
  if (used.empty()) {
    summary.method = options.method;
    summary.termination = IkTermination::kNoUsableMarker;
  } else if (options.method == IkMethod::kJacobianTranspose) {
    summary = SolveTranspose(goals, used, options, dofs);
  } else {
    summary = SolveDampedLeastSquares(goals, used, previous, options, dofs);
  }
  summary.markers_used = static_cast<int>(used.size());
  summary.residual = Residual(goals, used, *dofs, &summary.max_marker_residual);
  summary.residual_mm = summary.residual * face.mm_per_unit;
  summary.time_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

IkSummary IkSolver::SolveTranspose(const Eigen::Matrix3Xd& goals, const std::vector<int>& used,
                                   const IkOptions& options, Eigen::VectorXd* dofs) const {
  const FaceModel& face = deformer_->face();
  const int jaw = face.JawDof();
  IkSummary s;
  s.method = IkMethod::kJacobianTranspose;
  s.initial_residual = Residual(goals, used, *dofs);
  s.termination = IkTermination::kIterationCap;
  // The paper's approximate columns (method.md §8).
  auto column = [&](int k, const Eigen::Vector3d& e, int marker) -> Eigen::Vector3d {
    const int vertex = bindings_[marker].vertex;
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    if (k == jaw) {
      const Jaw& j = face.rig.jaw;
      c = face.jaw_weights[vertex] * j.axis.cross(e - j.pivot);
    } else if (k < jaw) {
      c = face.rig.muscles[k].AnchorPoint() - e;
    }
    if (correction_.size() != 0) c += correction_.block(XyzRow(marker), k, 3, 1);
    return c;
  };
  for (int it = 0; it < options.max_iterations; ++it) {
    s.iterations = it + 1;
    for (int j : used) {
      const MarkerBinding& b = bindings_[j];
      if (b.dofs.empty()) continue;
      const Eigen::Vector3d e = Marker(*dofs, j);
      double beta = options.beta;
      if (beta <= 0.0) {
        double norm2 = 0.0;
        for (int k : b.dofs) norm2 += column(k, e, j).squaredNorm();
        beta = norm2 > 0.0 ? 1.0 / norm2 : 0.0;
      }
      const Eigen::Vector3d delta_e = beta * (goals.col(j) - e);
      for (int k : b.dofs) {
        const double step = column(k, e, j).dot(delta_e);
        (*dofs)[k] = std::clamp((*dofs)[k] + step, lower_[k], upper_[k]);
      }
    }
    if (Residual(goals, used, *dofs) <= options.tolerance) {
      s.termination = IkTermination::kResidualTolerance;
      break;
    }
  }
  return s;
}

std::vector<int> IkSolver::ActiveDofs(const std::vector<int>& used, Eigen::Index dof_count) const {
  std::vector<int> active;
  std::vector<bool> seen(static_cast<size_t>(dof_count), false);
  for (int j : used) {
    for (int k : bindings_[j].dofs) seen[k] = true;
    if (correction_.size() != 0) {
      for (Eigen::Index k = 0; k < correction_.cols(); ++k) {
        if (correction_.block(XyzRow(j), k, 3, 1).squaredNorm() > 0.0) seen[static_cast<size_t>(k)] = true;
      }
    }
  }
  for (int k = 0; k < static_cast<int>(seen.size()); ++k) {
    const bool blink = static_cast<size_t>(k) < from_images_.size() && from_images_[static_cast<size_t>(k)];
    if (seen[k] && !blink) active.push_back(k);
  }
  return active;
}

Eigen::VectorXd IkSolver::MusclePriorWeights(const IkOptions& options, Eigen::Index dof_count) const {
  const FaceModel& face = deformer_->face();
  Eigen::VectorXd lm = Eigen::VectorXd::Zero(dof_count);
  if (options.muscle_prior_mm2 > 0.0 && options.prior == nullptr) {
    for (int k = 0; k < face.JawDof(); ++k) {
      const double range = std::max(upper_[k] - lower_[k], 1e-12);
      lm[k] = options.muscle_prior_mm2 / (face.mm_per_unit * face.mm_per_unit * range * range);
    }
  }
  return lm;
}

IkSummary IkSolver::SolveDampedLeastSquares(const Eigen::Matrix3Xd& goals, const std::vector<int>& used,
                                            const Eigen::VectorXd& previous, const IkOptions& options,
                                            Eigen::VectorXd* dofs) const {
  IkSummary s;
  s.method = IkMethod::kDampedLeastSquares;
  // The DOFs the used markers can move; every other DOF keeps its previous value.
  const std::vector<int> active = ActiveDofs(used, dofs->size());
  const int n = static_cast<int>(active.size());
  const int m = static_cast<int>(used.size());
  const double lt = options.lambda_temporal, lr = options.lambda_regularise;
  const DofPrior* prior = options.prior.get();
  if (prior != nullptr && prior->mean.size() != dofs->size()) {
    throw InputError("IK: the DOF prior has " + std::to_string(prior->mean.size()) + " DOFs, the face " +
                     std::to_string(dofs->size()));
  }
  // The muscle prior per DOF, in model units² per DOF unit² (0 for the jaw and the gaze).
  const Eigen::VectorXd lm = MusclePriorWeights(options, dofs->size());
  const bool corrected = correction_.size() != 0;
  Eigen::MatrixXd used_correction;
  if (corrected) {
    used_correction.resize(XyzRow(m), dofs->size());
    for (int row = 0; row < m; ++row)
      used_correction.middleRows(XyzRow(row), 3) = correction_.middleRows(XyzRow(used[row]), 3);
  }

  std::vector<int> vertices;
  Eigen::Matrix3Xd used_goals(3, m);
  for (int row = 0; row < m; ++row) {
    vertices.push_back(bindings_[used[row]].vertex);
    used_goals.col(row) = goals.col(used[row]);
  }
  Eigen::VectorXd r(XyzRow(m));
  Eigen::MatrixXd jac(XyzRow(m), n), full_jac;
  Eigen::Matrix3Xd positions;
  auto evaluate = [&](const Eigen::VectorXd& phi, bool with_jacobian) {
    deformer_->EvaluateVertices(phi, vertices, &positions, with_jacobian ? &full_jac : nullptr);
    positions -= used_goals;
    r = Eigen::Map<const Eigen::VectorXd>(positions.data(), XyzRow(m));
    if (corrected) r += used_correction * (phi - neutral_);
    if (with_jacobian) {
      for (int c = 0; c < n; ++c) {
        jac.col(c) = full_jac.col(active[c]);
        if (corrected) jac.col(c) += used_correction.col(active[c]);
      }
    }
    double cost = r.squaredNorm();
    for (int k : active) {
      cost += lt * (phi[k] - previous[k]) * (phi[k] - previous[k]) + lr * phi[k] * phi[k] + lm[k] * phi[k] * phi[k];
    }
    if (prior != nullptr) {
      // Over the active DOFs; the others keep their values, so their part is a constant.
      double q = 0.0;
      for (int a = 0; a < n; ++a) {
        const double da = phi[active[a]] - prior->mean[active[a]];
        for (int b = 0; b < n; ++b)
          q += da * prior->precision(active[a], active[b]) * (phi[active[b]] - prior->mean[active[b]]);
      }
      cost += q;
    }
    return cost;
  };

  double cost = evaluate(*dofs, true);
  s.initial_residual = std::sqrt(r.squaredNorm() / m);
  s.termination = IkTermination::kIterationCap;
  if (n == 0) {
    s.termination = IkTermination::kNoDofMoves;
    return s;
  }
  double mu = options.initial_damping;
  Eigen::VectorXd range(n);
  for (int c = 0; c < n; ++c) range[c] = std::max(upper_[active[c]] - lower_[active[c]], 1e-12);

  DlsWorkspace ws;
  for (int it = 0; it < options.max_iterations; ++it) {
    s.iterations = it + 1;
    if (std::sqrt(r.squaredNorm() / m) <= options.tolerance && lt == 0.0 && lr == 0.0 &&
        options.muscle_prior_mm2 == 0.0 && prior == nullptr) {
      s.termination = IkTermination::kResidualTolerance;
      break;
    }
    AssembleNormalEquations(jac, r, active, *dofs, previous, lm, lt, lr, prior, &ws.h, &ws.g);
    if (HoldDofsAtBounds(*dofs, active, ws.g, lower_, upper_, range, &ws.free) <= 1e-30) {
      s.termination = IkTermination::kProjectedGradient;
      break;
    }
    bool accepted = false;
    double step_size = 0.0;
    for (int attempt = 0; attempt < 12 && !accepted; ++attempt) {
      DampedTrial(active, *dofs, mu, lower_, upper_, &ws);
      const Eigen::VectorXd& trial = ws.trial;
      ws.saved_r = r;
      const double trial_cost = evaluate(trial, false);
      if (trial_cost < cost) {
        step_size = 0.0;
        for (int c = 0; c < n; ++c) {
          step_size = std::max(step_size, std::abs(trial[active[c]] - (*dofs)[active[c]]) / range[c]);
        }
        *dofs = trial;
        cost = evaluate(*dofs, true);
        mu = std::max(mu / 4.0, 1e-12);
        accepted = true;
      } else {
        r = ws.saved_r;
        mu *= 8.0;
      }
    }
    if (!accepted) {
      s.termination = IkTermination::kNoDecrease;
      break;
    }
    if (step_size <= options.step_tolerance) {
      s.termination = IkTermination::kStepTolerance;
      break;
    }
  }
  return s;
}

Eigen::MatrixXd IkSolver::MarkerJacobian(const Eigen::VectorXd& dofs) const {
  const int n = deformer_->face().DofCount();
  Eigen::MatrixXd jac(3 * bindings_.size(), n);
  for (size_t j = 0; j < bindings_.size(); ++j) {
    jac.block(3 * static_cast<Eigen::Index>(j), 0, 3, n) = deformer_->VertexJacobian(dofs, bindings_[j].vertex);
  }
  if (correction_.size() != 0) jac += correction_;
  return jac;
}

Observability IkSolver::Analyse(const Eigen::VectorXd& dofs, double relative_tolerance, double alike_cosine) const {
  const FaceModel& face = deformer_->face();
  const int n = face.DofCount();
  const Eigen::MatrixXd jac = MarkerJacobian(dofs);
  const std::vector<Dof> info = face.Dofs();
  Observability out;
  std::vector<int> observed;
  for (int k = 0; k < n; ++k) {
    // A blink or the gaze is never solved from the markers (BindMarkers), whatever a lid does to a
    // sticker.
    const DofType type = info[static_cast<size_t>(k)].type;
    if (jac.col(k).norm() == 0.0 || type == DofType::kLid || type == DofType::kGaze) {
      out.unobserved.push_back(k);
    } else {
      observed.push_back(k);
    }
  }
  if (observed.empty()) return out;
  // Columns scaled by each DOF's range, so the test compares motions over the full range.
  Eigen::MatrixXd scaled(jac.rows(), static_cast<Eigen::Index>(observed.size()));
  for (size_t c = 0; c < observed.size(); ++c) {
    const Dof& d = info[observed[c]];
    scaled.col(static_cast<Eigen::Index>(c)) = jac.col(observed[c]) * std::max(d.max - d.min, 1e-12);
  }
  for (Eigen::Index c1 = 0; c1 < scaled.cols(); ++c1) {
    for (Eigen::Index c2 = c1 + 1; c2 < scaled.cols(); ++c2) {
      const double cosine = scaled.col(c1).dot(scaled.col(c2)) / (scaled.col(c1).norm() * scaled.col(c2).norm());
      if (std::abs(cosine) >= alike_cosine) out.alike.push_back({observed[c1], observed[c2], cosine});
    }
  }
  std::sort(out.alike.begin(), out.alike.end(),
            [](const Observability::AlikePair& x, const Observability::AlikePair& y) {
              return std::abs(x.cosine) > std::abs(y.cosine);
            });
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(scaled, Eigen::ComputeFullV);
  out.singular_values = svd.singularValues();
  const double cutoff = relative_tolerance * out.singular_values[0];
  const Eigen::Index cols = scaled.cols();
  out.rank = 0;
  for (Eigen::Index i = 0; i < out.singular_values.size(); ++i) {
    if (out.singular_values[i] > cutoff) ++out.rank;
  }
  // Null space: the right singular vectors past the rank (and any beyond the row count).
  const Eigen::MatrixXd null = svd.matrixV().rightCols(cols - out.rank);
  for (Eigen::Index c = 0; c < cols; ++c) {
    if (null.cols() > 0 && null.row(c).norm() > 1e-6) out.ambiguous.push_back(observed[c]);
  }
  return out;
}

}  // namespace facecap
