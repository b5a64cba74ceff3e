#include "ik/performer.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

#include "util/error.h"
#include "util/file_util.h"
#include "util/stats.h"

namespace facecap {
namespace {

// Each DOF's range over a take's solved frames.
void SetTakeRange(const std::vector<Eigen::VectorXd>& dofs, PerformerModel* model) {
  const auto n = model->gain.size();
  model->take_min = Eigen::VectorXd::Constant(n, std::numeric_limits<double>::infinity());
  model->take_max = Eigen::VectorXd::Constant(n, -std::numeric_limits<double>::infinity());
  for (const Eigen::VectorXd& d : dofs) {
    model->take_min = model->take_min.cwiseMin(d);
    model->take_max = model->take_max.cwiseMax(d);
  }
}

TakeSolve SolveWith(const IkSolver& solver, const TakeGoals& take, const IkOptions& ik) {
  TakeSolve out;
  const FaceModel& face = solver.deformer().face();
  Eigen::VectorXd previous = face.NeutralDofs(), dofs;
  for (std::size_t f = 0; f < take.goals.size(); ++f) {
    const IkSummary s = solver.Solve(take.goals[f], take.valid[f], previous, ik, &dofs);
    out.dofs.push_back(dofs);
    out.residual_mm.push_back(s.residual_mm);
    previous = dofs;
  }
  return out;
}

// The ridge regression of one marker's unexplained motion on its local DOFs (normal equations
// `ztz` p × p with the ridge, `zty` p × 3): the jaw first, alone, then the muscles on what it
// leaves. Motion that follows the jaw is skin pulled by the bone (a real upper lip that rises as
// the mouth opens, mouth corners that come closer); a muscle that the solve happens to move with
// the jaw would otherwise share it, and would then drive the avatar's muscle with every opening.
Eigen::MatrixXd LocalTerms(const Eigen::MatrixXd& ztz, const Eigen::MatrixXd& zty, const std::vector<int>& ks,
                           int jaw_dof) {
  const auto p = static_cast<Eigen::Index>(ks.size());
  const auto jaw_at = std::find(ks.begin(), ks.end(), jaw_dof);
  if (jaw_at == ks.end() || p == 1) return ztz.ldlt().solve(zty);
  const Eigen::Index jq = jaw_at - ks.begin();
  Eigen::MatrixXd coef(p, 3);
  coef.row(jq) = zty.row(jq) / ztz(jq, jq);
  std::vector<Eigen::Index> muscles;
  for (Eigen::Index q = 0; q < p; ++q) {
    if (q != jq) muscles.push_back(q);
  }
  const auto o = static_cast<Eigen::Index>(muscles.size());
  Eigen::MatrixXd a(o, o), b(o, 3);
  for (Eigen::Index r = 0; r < o; ++r) {
    for (Eigen::Index c = 0; c < o; ++c) a(r, c) = ztz(muscles[r], muscles[c]);
    b.row(r) = zty.row(muscles[r]) - ztz(muscles[r], jq) * coef.row(jq);
  }
  const Eigen::MatrixXd rest = a.ldlt().solve(b);
  for (Eigen::Index r = 0; r < o; ++r) coef.row(muscles[r]) = rest.row(r);
  return coef;
}

}  // namespace

void PerformerFitOptions::Validate() const {
  auto fail = [](const std::string& what) { throw InputError("performer calibration: " + what); };
  if (iterations < 1) fail("iterations must be >= 1");
  if (!(first_pass_muscle_prior_mm2 >= 0.0 && std::isfinite(first_pass_muscle_prior_mm2))) {
    fail("first_pass_muscle_prior_mm2 must be >= 0");
  }
  if (!(muscle_prior_mm2 >= 0.0 && std::isfinite(muscle_prior_mm2))) fail("muscle_prior_mm2 must be >= 0");
  if (!(ridge_frames > 0.0 && std::isfinite(ridge_frames))) fail("ridge_frames must be > 0");
  if (!(reach_mm >= 0.0 && std::isfinite(reach_mm))) fail("reach_mm must be >= 0");
  if (!(gain_step > 1.0 && std::isfinite(gain_step))) fail("gain_step must be > 1");
  if (!(explained_mm >= 0.0 && std::isfinite(explained_mm))) fail("explained_mm must be >= 0");
  if (!(explained_p95_mm >= 0.0 && std::isfinite(explained_p95_mm))) fail("explained_p95_mm must be >= 0");
  if (!(min_improvement >= 0.0 && min_improvement < 1.0)) fail("min_improvement must lie in [0, 1)");
  if (!(min_pinned_drop >= 0.0 && min_pinned_drop <= 1.0)) fail("min_pinned_drop must lie in [0, 1]");
  if (!(prior_along >= 0.0 && std::isfinite(prior_along))) fail("prior_along must be >= 0");
  if (!(gain_quantile > 0.5 && gain_quantile < 1.0)) fail("gain_quantile must lie in (0.5, 1)");
  if (!(gain_fill > 0.0 && gain_fill <= 1.0)) fail("gain_fill must lie in (0, 1]");
  if (!(max_gain >= 1.0 && std::isfinite(max_gain))) fail("max_gain must be >= 1");
}

TakeSolve SolveTake(const IkSolver& solver, const TakeGoals& take, const IkOptions& ik,
                    const PerformerModel* performer) {
  IkSolver s = solver;
  s.SetCorrection(performer != nullptr && !performer->empty() ? performer->correction : Eigen::MatrixXd());
  return SolveWith(s, take, ik);
}

namespace {

// The take must be long enough and show every marker somewhere.
void CheckCalibrationTake(const std::vector<MarkerBinding>& bindings, const TakeGoals& take,
                          const std::string& source) {
  const int markers = static_cast<int>(bindings.size());
  const int frames = static_cast<int>(take.goals.size());
  if (take.valid.size() != take.goals.size()) throw InputError(source + ": the valid flags do not match the frames");
  constexpr int kMinFrames = 30;
  if (frames < kMinFrames) {
    throw InputError(source + ": " + std::to_string(frames) +
                     " solved frames; calibrating a performer needs at least " + std::to_string(kMinFrames) +
                     " (a take of the performer's range of motion)");
  }
  for (int j = 0; j < markers; ++j) {
    bool seen = false;
    for (int f = 0; f < frames && !seen; ++f) seen = take.valid[f].empty() || take.valid[f][j];
    if (!seen) {
      throw InputError(source + ": marker '" + bindings[j].name +
                       "' is lost throughout the take; calibrating needs every marker (check its sticker)");
    }
  }
}

// Which DOFs may take a term at which marker: skin DOFs (muscles and the jaw) whose reach (the
// vertices they move) passes within `reach_mm` of it: skin carries a muscle's pull a little
// beyond the model's zone, not across the face.
std::vector<std::vector<int>> LocalDofs(const IkSolver& solver, double reach_mm) {
  const FaceModel& face = solver.deformer().face();
  const std::vector<MarkerBinding>& bindings = solver.bindings();
  const int markers = static_cast<int>(bindings.size());
  const int skin_dofs = face.JawDof() + 1;
  const FaceDeformer& deformer = solver.deformer();
  const double reach = reach_mm / face.mm_per_unit;
  std::vector<std::vector<int>> local(static_cast<std::size_t>(markers));
  for (int k = 0; k < skin_dofs; ++k) {
    std::vector<int> moved;
    if (k == face.JawDof()) {
      for (int v = 0; v < face.VertexCount(); ++v) {
        if (face.jaw_weights[v] > 0.0) moved.push_back(v);
      }
    } else {
      moved = deformer.MuscleCandidates(k);
    }
    for (int j = 0; j < markers; ++j) {
      const Eigen::Vector3d p = face.neutral.col(bindings[j].vertex);
      bool near = false;
      for (std::size_t i = 0; i < moved.size() && !near; ++i) near = (face.neutral.col(moved[i]) - p).norm() <= reach;
      if (near) local[j].push_back(k);
    }
  }
  return local;
}

// FitPerformer's state, shared by its passes.
struct PerformerFitState {
  PerformerFitState(const IkSolver& solver_in, const TakeGoals& take_in, const IkOptions& ik_in,
                    const PerformerFitOptions& options_in)
      : take(take_in),
        ik(ik_in),
        options(options_in),
        face(solver_in.deformer().face()),
        bindings(solver_in.bindings()),
        markers(static_cast<int>(bindings.size())),
        n(face.DofCount()),
        frames(static_cast<int>(take_in.goals.size())),
        skin_dofs(face.JawDof() + 1) {}

  const TakeGoals& take;
  const IkOptions& ik;
  const PerformerFitOptions& options;
  const FaceModel& face;
  const std::vector<MarkerBinding>& bindings;
  const int markers, n, frames;
  const int skin_dofs;                  // the muscles and the jaw
  std::vector<std::vector<int>> local;  // per marker, the skin DOFs that may take a term at it
  std::vector<Dof> info;
  Eigen::VectorXd neutral, range;
  PerformerModel model;
  Eigen::MatrixXd local_terms, mean_jacobian;
  TakeSolve before;  // the solve without a correction
  double pinned_before = 0.0;
};

// The fit's verdict that the take is the face's own: no correction, the model's own motion.
PerformerModel AsTheFace(PerformerFitState* st) {
  PerformerModel& model = st->model;
  model.correction = Eigen::MatrixXd::Zero(XyzRow(st->markers), st->n);
  model.gain = Eigen::VectorXd::Ones(st->n);
  model.muscle_prior_mm2 = st->ik.muscle_prior_mm2;
  model.preset_prior = false;
  model.residual_mm_median_after = model.residual_mm_median_before;
  model.residual_mm_p95_after = model.residual_mm_p95_before;
  model.pinned_fraction_before = model.pinned_fraction_after = st->pinned_before;
  SetTakeRange(st->before.dofs, &model);
  model.explained_by_face = true;
  return model;
}

// A gain scales the DOF's whole marker motion, the model's and its local terms alike: the local
// terms are per unit of the performer's own activation g_k φ_k.
Eigen::MatrixXd Correction(const PerformerFitState& st) {
  Eigen::MatrixXd c(3 * st.markers, st.n);
  for (int k = 0; k < st.n; ++k) {
    c.col(k) = st.model.gain[k] * st.local_terms.col(k) + (st.model.gain[k] - 1.0) * st.mean_jacobian.col(k);
  }
  return c;
}

// The mean of `plain`'s marker Jacobian over (a sample of) the take's solved frames.
void AverageJacobian(const IkSolver& plain, const TakeSolve& solve, PerformerFitState* st) {
  st->mean_jacobian.setZero();
  const int stride = std::max(1, st->frames / 200);
  int sampled = 0;
  for (int f = 0; f < st->frames; f += stride, ++sampled) st->mean_jacobian += plain.MarkerJacobian(solve.dofs[f]);
  st->mean_jacobian /= std::max(sampled, 1);
}

// Each marker's motion that the face's model leaves unexplained, regressed (ridge) on the
// skin DOFs near it, in units of their ranges: local_terms refitted from zero each pass.
void RefitLocalTerms(const IkSolver& plain, const TakeSolve& solve, PerformerFitState* st) {
  const TakeGoals& take = st->take;
  const Eigen::MatrixXd c = Correction(*st);
  for (int j = 0; j < st->markers; ++j) {
    const std::vector<int>& ks = st->local[j];
    if (ks.empty()) continue;
    const auto p = static_cast<Eigen::Index>(ks.size());
    Eigen::MatrixXd ztz = Eigen::MatrixXd::Zero(p, p);
    Eigen::MatrixXd zty = Eigen::MatrixXd::Zero(p, 3);
    for (int f = 0; f < st->frames; ++f) {
      if (!take.valid[f].empty() && !take.valid[f][j]) continue;
      const Eigen::Vector3d goal = take.goals[f].col(j);
      if (!goal.allFinite()) continue;
      const Eigen::VectorXd d = solve.dofs[f] - st->neutral;
      Eigen::Vector3d model_pos =
          plain.deformer().DeformVertex(solve.dofs[f], st->bindings[j].vertex) + c.middleRows(XyzRow(j), 3) * d;
      const Eigen::VectorXd active = st->model.gain.cwiseProduct(d);  // the performer's activations
      Eigen::Vector3d y = goal - model_pos + st->local_terms.middleRows(XyzRow(j), 3) * active;
      Eigen::VectorXd z(p);
      for (Eigen::Index q = 0; q < p; ++q) z[q] = active[ks[q]] / st->range[ks[q]];
      ztz.noalias() += z * z.transpose();
      zty.noalias() += z * y.transpose();
    }
    ztz.diagonal().array() += st->options.ridge_frames;
    const Eigen::MatrixXd coef = LocalTerms(ztz, zty, ks, st->face.JawDof());  // p × 3, per unit of range
    st->local_terms.middleRows(XyzRow(j), 3).setZero();
    for (Eigen::Index q = 0; q < p; ++q) {
      st->local_terms.block(XyzRow(j), ks[q], 3, 1) = coef.row(q).transpose() / st->range[ks[q]];
    }
  }
}

// Gains: a DOF that the take drives against a bound other than its rest value.
void GrowGains(const TakeSolve& solve, PerformerFitState* st) {
  const PerformerFitOptions& options = st->options;
  const std::vector<Dof>& info = st->info;
  const Eigen::VectorXd& neutral = st->neutral;
  for (int k = 0; k < st->skin_dofs; ++k) {
    std::vector<double> v;
    v.reserve(solve.dofs.size());
    for (const Eigen::VectorXd& d : solve.dofs) v.push_back(d[k]);
    const double hi = Quantile(v, options.gain_quantile), lo = Quantile(v, 1.0 - options.gain_quantile);
    double need = 1.0;
    if (info[k].max > neutral[k]) {
      need = std::max(need, (hi - neutral[k]) / (options.gain_fill * (info[k].max - neutral[k])));
    }
    if (info[k].min < neutral[k]) {
      need = std::max(need, (neutral[k] - lo) / (options.gain_fill * (neutral[k] - info[k].min)));
    }
    // A DOF at its bound shows only that it needs more: grow by a quarter at a time.
    if (need > 1.0)
      st->model.gain[k] = std::min(options.max_gain, st->model.gain[k] * std::min(need * 1.15, options.gain_step));
  }
}

// The last solve, with the fitted correction, and its report; the take's own face when the
// correction does not earn its keep.
PerformerModel FinalSolve(PerformerFitState* st, IkSolver* s, IkOptions later) {
  PerformerModel& model = st->model;
  const PerformerFitOptions& options = st->options;
  model.correction = Correction(*st);
  s->SetCorrection(model.correction);
  later.muscle_prior_mm2 = model.muscle_prior_mm2;
  const TakeSolve solve = SolveWith(*s, st->take, later);
  model.residual_mm_median_after = Quantile(solve.residual_mm, 0.5);
  model.residual_mm_p95_after = Quantile(solve.residual_mm, 0.95);
  // A model that neither explains clearly more of the motion nor frees the bounds has fitted
  // the noise of a take the face already explains.
  const double pinned_before = st->pinned_before;
  const double pinned_after = CountPinned(st->face, solve.dofs).fraction;
  model.pinned_fraction_before = pinned_before;
  model.pinned_fraction_after = pinned_after;
  const double keep = 1.0 - options.min_improvement;
  const bool explains_more = model.residual_mm_median_after <= keep * model.residual_mm_median_before ||
                             model.residual_mm_p95_after <= keep * model.residual_mm_p95_before;
  const bool frees_bounds =
      pinned_after <= pinned_before - options.min_pinned_drop && pinned_after <= 0.5 * pinned_before;
  if (!explains_more && !frees_bounds) {
    return AsTheFace(st);
  }
  SetTakeRange(solve.dofs, &model);
  return model;
}

}  // namespace

PerformerModel FitPerformer(const IkSolver& solver, const TakeGoals& take, const IkOptions& ik,
                            const PerformerFitOptions& options_in, const std::string& source) {
  options_in.Validate();
  PerformerFitOptions options = options_in;
  ik.Validate();
  CheckCalibrationTake(solver.bindings(), take, source);

  PerformerFitState st(solver, take, ik, options);
  const FaceModel& face = st.face;
  const int n = st.n;
  st.local = LocalDofs(solver, options.reach_mm);
  st.info = face.Dofs();
  st.neutral = face.NeutralDofs();
  st.range.resize(n);
  for (int k = 0; k < n; ++k) st.range[k] = std::max(st.info[k].max - st.info[k].min, 1e-12);

  PerformerModel& model = st.model;
  model.face = face.name;
  model.source = source;
  model.frames = st.frames;
  for (const MarkerBinding& b : st.bindings) model.marker_names.push_back(b.name);
  model.dof_names = face.DofNames();
  model.gain = Eigen::VectorXd::Ones(n);
  st.local_terms = Eigen::MatrixXd::Zero(XyzRow(st.markers), n);
  st.mean_jacobian = Eigen::MatrixXd::Zero(XyzRow(st.markers), n);

  IkSolver s = solver;
  s.SetCorrection(Eigen::MatrixXd());
  st.before = SolveWith(s, take, ik);
  model.residual_mm_median_before = Quantile(st.before.residual_mm, 0.5);
  model.residual_mm_p95_before = Quantile(st.before.residual_mm, 0.95);
  // A performer the face model already explains (little residual, nothing against a bound) is
  // the face: correcting it would only fit its noise.
  st.pinned_before = CountPinned(face, st.before.dofs).fraction;
  if (model.residual_mm_median_before <= options.explained_mm &&
      model.residual_mm_p95_before <= options.explained_p95_mm) {
    return AsTheFace(&st);
  }

  IkOptions first = ik, later = ik;
  first.muscle_prior_mm2 = std::max(ik.muscle_prior_mm2, options.first_pass_muscle_prior_mm2);
  later.muscle_prior_mm2 = std::max(ik.muscle_prior_mm2, options.muscle_prior_mm2);
  model.muscle_prior_mm2 = later.muscle_prior_mm2;
  if (options.presets != nullptr) {
    later.prior = std::make_shared<const DofPrior>(
        PresetPrior(face, *options.presets, later.muscle_prior_mm2, options.prior_along));
    model.preset_prior = true;
    model.prior_along = options.prior_along;
  }
  for (int it = 0; it < options.iterations; ++it) {
    s.SetCorrection(Correction(st));
    const TakeSolve solve = SolveWith(s, take, it == 0 ? first : later);
    // The model's own Jacobian over the take (the gains scale it), without the correction.
    IkSolver plain = solver;
    plain.SetCorrection(Eigen::MatrixXd());
    AverageJacobian(plain, solve, &st);
    RefitLocalTerms(plain, solve, &st);
    GrowGains(solve, &st);
  }
  return FinalSolve(&st, &s, later);
}

DofPrior PresetPrior(const FaceModel& face, const ExpressionPresets& presets, double cost_mm2, double along) {
  if (!(cost_mm2 >= 0.0 && std::isfinite(cost_mm2)) || !(along >= 0.0 && std::isfinite(along))) {
    throw InputError("preset prior: the cost and the weight along the presets must be finite and >= 0");
  }
  const int n = face.DofCount(), m = face.JawDof();
  const std::vector<Dof> info = face.Dofs();
  Eigen::VectorXd range(m);
  for (int k = 0; k < m; ++k) range[k] = std::max(info[k].max - info[k].min, 1e-12);
  Eigen::MatrixXd cov = Eigen::MatrixXd::Identity(m, m);
  for (const Eigen::VectorXd& b : presets.dofs) {
    if (b.size() != n) throw InputError("preset prior: a preset does not match the face's DOFs");
    const Eigen::VectorXd z = b.head(m).cwiseQuotient(range);
    if (z.norm() < 1e-9) continue;
    const Eigen::VectorXd u = z.normalized();
    cov += along * u * u.transpose();
  }
  const Eigen::MatrixXd precision_z =
      cov.ldlt().solve(Eigen::MatrixXd::Identity(m, m)) * (cost_mm2 / (face.mm_per_unit * face.mm_per_unit));
  DofPrior prior;
  prior.mean = Eigen::VectorXd::Zero(n);
  prior.precision = Eigen::MatrixXd::Zero(n, n);
  for (int k = 0; k < m; ++k) {
    for (int l = 0; l < m; ++l) prior.precision(k, l) = precision_z(k, l) / (range[k] * range[l]);
  }
  return prior;
}

PinnedReport CountPinned(const FaceModel& face, const std::vector<Eigen::VectorXd>& dofs, double tolerance) {
  PinnedReport out;
  if (dofs.empty()) return out;
  const std::vector<Dof> info = face.Dofs();
  const Eigen::VectorXd rest = face.NeutralDofs();
  std::vector<int> per(info.size(), 0);
  int any = 0;
  for (const Eigen::VectorXd& d : dofs) {
    bool pinned = false;
    for (std::size_t k = 0; k < info.size(); ++k) {
      if (info[k].type == DofType::kLid) continue;  // a closed lid is a blink, not a solve held at a bound
      const auto kk = static_cast<Eigen::Index>(k);
      const double tol = tolerance * (info[k].max - info[k].min);
      const bool hi = info[k].max != rest[kk] && d[kk] >= info[k].max - tol;
      const bool lo = info[k].min != rest[kk] && d[kk] <= info[k].min + tol;
      if (hi || lo) {
        ++per[k];
        pinned = true;
      }
    }
    any += pinned;
  }
  const auto frames = static_cast<double>(dofs.size());
  out.fraction = any / frames;
  for (std::size_t k = 0; k < info.size(); ++k) {
    if (per[k] > 0) out.per_dof.emplace_back(info[k].name, per[k] / frames);
  }
  return out;
}

void PerformerModel::CheckFor(const FaceModel& face_model, const std::vector<MarkerBinding>& bindings,
                              const std::string& where) const {
  if (face != face_model.name) {
    throw InputError(where + ": the performer file was made for face '" + face + "', not '" + face_model.name +
                     "'; calibrate the performer on this face (facecap-cli calibrate-performer)");
  }
  std::vector<std::string> names;
  names.reserve(bindings.size());
  for (const MarkerBinding& b : bindings) names.push_back(b.name);
  if (names != marker_names) {
    std::string have, want;
    for (const std::string& m : marker_names) have += (have.empty() ? "" : ", ") + m;
    for (const std::string& m : names) want += (want.empty() ? "" : ", ") + m;
    throw InputError(where + ": the performer file was fitted to the markers " + have + " but this take drives " +
                     want + "; calibrate the performer with this marker template");
  }
  if (dof_names != face_model.DofNames()) {
    throw InputError(where + ": the performer file's DOFs differ from face '" + face_model.name +
                     "' (its muscles were edited since); calibrate the performer again");
  }
}

Json PerformerModel::ToJson(double mm_per_unit) const {
  Json dofs = Json::object();
  for (std::size_t k = 0; k < dof_names.size(); ++k) {
    const auto kk = static_cast<Eigen::Index>(k);
    dofs[dof_names[k]] = {{"gain", gain[kk]}, {"take_range", {take_min[kk], take_max[kk]}}};
  }
  Json columns = Json::object();
  for (std::size_t j = 0; j < marker_names.size(); ++j) {
    Json per = Json::object();
    for (std::size_t k = 0; k < dof_names.size(); ++k) {
      const Eigen::Vector3d c = correction.block(3 * static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(k), 3, 1);
      if (c.squaredNorm() > 0.0) per[dof_names[k]] = FromVec3(c);
    }
    columns[marker_names[j]] = per;
  }
  return {{"format", "facecap.performer"},
          {"version", 1},
          {"face", face},
          {"units_mm_per_unit", mm_per_unit},
          {"markers", marker_names},
          {"dof_order", dof_names},
          {"muscle_prior_mm2", muscle_prior_mm2},
          {"prior", preset_prior ? "presets" : "muscles"},
          {"prior_along", prior_along},
          {"explained_by_face", explained_by_face},
          {"fitted_from", {{"source", source}, {"frames", frames}}},
          {"residual_mm",
           {{"before", {{"median", residual_mm_median_before}, {"p95", residual_mm_p95_before}}},
            {"after", {{"median", residual_mm_median_after}, {"p95", residual_mm_p95_after}}}}},
          {"pinned_fraction", {{"before", pinned_fraction_before}, {"after", pinned_fraction_after}}},
          {"dofs", dofs},
          {"correction", columns}};
}

PerformerModel PerformerModel::FromJson(const std::string& text, const std::string& src) {
  const Json doc = ParseJson(text, src);
  CheckFormat(doc, "facecap.performer", 1, src);
  PerformerModel m;
  m.face = GetString(doc, "face", src);
  const Json& markers = Field(doc, "markers", src);
  if (!markers.is_array() || markers.empty()) throw InputError(src + ": markers: expected a list of marker names");
  for (const Json& v : markers) {
    if (!v.is_string()) throw InputError(src + ": markers: expected a list of marker names");
    m.marker_names.push_back(v.get<std::string>());
  }
  const Json& dofs = Field(doc, "dofs", src);
  if (!dofs.is_object() || dofs.empty()) throw InputError(src + ": dofs: expected an object {\"DOF\": {\"gain\": …}}");
  // A JSON object's keys carry no order: "dof_order" gives the face's (the file writes it).
  std::vector<std::string> order;
  if (HasField(doc, "dof_order")) {
    for (const Json& v : Field(doc, "dof_order", src)) {
      if (!v.is_string()) throw InputError(src + ": dof_order: expected DOF names");
      order.push_back(v.get<std::string>());
    }
  } else {
    for (auto it = dofs.begin(); it != dofs.end(); ++it) order.push_back(it.key());
  }
  const auto n = static_cast<Eigen::Index>(order.size());
  m.dof_names = order;
  m.gain.resize(n);
  m.take_min.resize(n);
  m.take_max.resize(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const std::string where = src + ": dofs." + order[static_cast<std::size_t>(k)];
    const Json& d = Field(dofs, order[static_cast<std::size_t>(k)].c_str(), src + ": dofs");
    m.gain[k] = GetNumber(d, "gain", where);
    if (!(m.gain[k] > 0.0)) throw InputError(where + ".gain: expected a number > 0");
    const Json& r = Field(d, "take_range", where);
    if (!r.is_array() || r.size() != 2 || !r[0].is_number() || !r[1].is_number()) {
      throw InputError(where + ".take_range: expected [min, max]");
    }
    m.take_min[k] = r[0].get<double>();
    m.take_max[k] = r[1].get<double>();
  }
  const auto rows = static_cast<Eigen::Index>(3 * m.marker_names.size());
  m.correction = Eigen::MatrixXd::Zero(rows, n);
  const Json& cross = Field(doc, "correction", src);
  if (!cross.is_object()) throw InputError(src + ": correction: expected {\"marker\": {\"DOF\": [x, y, z]}}");
  for (auto it = cross.begin(); it != cross.end(); ++it) {
    const auto mj = std::find(m.marker_names.begin(), m.marker_names.end(), it.key());
    if (mj == m.marker_names.end())
      throw InputError(src + ": correction." + it.key() + ": not one of the file's markers");
    if (!it.value().is_object()) throw InputError(src + ": correction." + it.key() + ": expected {\"DOF\": [x, y, z]}");
    for (auto d = it.value().begin(); d != it.value().end(); ++d) {
      const auto dk = std::find(order.begin(), order.end(), d.key());
      const std::string where = src + ": correction." + it.key() + "." + d.key();
      if (dk == order.end()) throw InputError(where + ": not one of the file's DOFs");
      m.correction.block(3 * (mj - m.marker_names.begin()), dk - order.begin(), 3, 1) = ToVec3(d.value(), where);
    }
  }
  m.muscle_prior_mm2 = GetNumberOr(doc, "muscle_prior_mm2", 0.0, src);
  const std::string prior = GetStringOr(doc, "prior", "muscles", src);
  if (prior != "presets" && prior != "muscles") throw InputError(src + ": prior: expected \"presets\" or \"muscles\"");
  m.preset_prior = prior == "presets";
  m.prior_along = GetNumberOr(doc, "prior_along", 10.0, src);
  if (!(m.prior_along >= 0.0 && std::isfinite(m.prior_along)))
    throw InputError(src + ": prior_along: expected a number >= 0");
  if (HasField(doc, "explained_by_face")) {
    if (!doc["explained_by_face"].is_boolean()) throw InputError(src + ": explained_by_face: expected true or false");
    m.explained_by_face = doc["explained_by_face"].get<bool>();
  }
  if (!(m.muscle_prior_mm2 >= 0.0 && std::isfinite(m.muscle_prior_mm2))) {
    throw InputError(src + ": muscle_prior_mm2: expected a number >= 0");
  }
  if (HasField(doc, "fitted_from")) {
    const Json& f = Field(doc, "fitted_from", src);
    m.source = GetStringOr(f, "source", "", src + ": fitted_from");
    m.frames = static_cast<int>(GetNumberOr(f, "frames", 0, src + ": fitted_from"));
  }
  if (HasField(doc, "residual_mm")) {
    const Json& r = Field(doc, "residual_mm", src);
    if (HasField(r, "before")) {
      m.residual_mm_median_before = GetNumberOr(r["before"], "median", 0.0, src + ": residual_mm.before");
      m.residual_mm_p95_before = GetNumberOr(r["before"], "p95", 0.0, src + ": residual_mm.before");
    }
    if (HasField(r, "after")) {
      m.residual_mm_median_after = GetNumberOr(r["after"], "median", 0.0, src + ": residual_mm.after");
      m.residual_mm_p95_after = GetNumberOr(r["after"], "p95", 0.0, src + ": residual_mm.after");
    }
  }
  if (HasField(doc, "pinned_fraction")) {
    const Json& p = Field(doc, "pinned_fraction", src);
    m.pinned_fraction_before = GetNumberOr(p, "before", 0.0, src + ": pinned_fraction");
    m.pinned_fraction_after = GetNumberOr(p, "after", 0.0, src + ": pinned_fraction");
  }
  return m;
}

Json PerformerModel::SummaryJson(const std::string& from) const {
  const PerformerModel& m = *this;
  Json out = {{"from", from}};
  if (m.empty()) return out;
  if (m.explained_by_face) {
    out["fitted"] = "nothing: the face model explains this take";
    out["residual_mm_without"] = {{"median", m.residual_mm_median_before}, {"p95", m.residual_mm_p95_before}};
    return out;
  }
  Json gains = Json::object();
  for (std::size_t k = 0; k < m.dof_names.size(); ++k) {
    const double g = m.gain[static_cast<Eigen::Index>(k)];
    if (g != 1.0) gains[m.dof_names[k]] = g;
  }
  // The largest corrections: a DOF's motion of a marker beyond the face model's, in mm over the
  // DOF's range in the take.
  std::vector<std::tuple<double, std::string, std::string>> terms;
  for (std::size_t j = 0; j < m.marker_names.size(); ++j) {
    for (std::size_t k = 0; k < m.dof_names.size(); ++k) {
      const auto kk = static_cast<Eigen::Index>(k);
      const double span = m.take_max.size() == m.correction.cols() ? m.take_max[kk] - m.take_min[kk] : 0.0;
      const double mm = m.correction.block(3 * static_cast<Eigen::Index>(j), kk, 3, 1).norm() * span;
      if (mm > 0.0) terms.emplace_back(mm, m.marker_names[j], m.dof_names[k]);
    }
  }
  std::sort(terms.rbegin(), terms.rend());
  Json largest = Json::array();
  for (std::size_t i = 0; i < std::min<std::size_t>(terms.size(), 5); ++i) {
    largest.push_back(
        {{"marker", std::get<1>(terms[i])}, {"dof", std::get<2>(terms[i])}, {"mm", std::get<0>(terms[i])}});
  }
  out["gains"] = gains;
  out["largest_corrections"] = largest;
  out["residual_mm_without"] = {{"median", m.residual_mm_median_before}, {"p95", m.residual_mm_p95_before}};
  return out;
}

void PerformerModel::Save(const std::filesystem::path& path, double mm_per_unit) const {
  WriteFileAtomic(path, ToJson(mm_per_unit).dump(2) + "\n");
}

PerformerModel PerformerModel::Load(const std::filesystem::path& path) {
  return FromJson(ReadTextFile(path), path.string());
}

}  // namespace facecap
