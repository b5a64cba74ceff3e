// A performer's own face as the IK sees it (docs/method.md "Performer calibration").
//
// The face model is not the performer: a real upper lip rises as the jaw opens where the model's
// does not, a real smile moves the cheek further than the model's zygomatic. Left alone, the IK
// explains such motion with whatever muscle can move the marker, and pins it at its bound (a
// sneer while the jaw opens). The performer model adds, per marker j, a linear correction of the
// face's forward model e_j (model units):
//
//   m_j(φ) = e_j(φ) + C_j (φ − φ₀)          C_j: 3 × DOFs, φ₀ the neutral DOFs
//
// fitted from a take of that performer (FitPerformer), alternating a solve of every frame with a
// ridge regression of what the solve left unexplained:
//  - local terms L_k: each DOF's extra motion of the markers near what it moves (the upper lip
//    with the jaw; the cheek with the smile), regressed on the performer's activations g_k φ_k;
//  - gains g_k: a scale of a DOF's whole marker motion where the take drives it against its
//    bound, C_k = g_k L_k + (g_k − 1) J̄_k (J̄ its mean Jacobian over the take). The DOFs φ stay
//    the face's own: a gain of 1.4 on the jaw means the performer's widest open is the avatar's.
// The first solve weighs every muscle heavily (a muscle must clearly fit before it moves), so
// that motion no muscle of the model makes stays in the residual for the local terms to take
// rather than in a muscle against its bound; the later solves, and the performer's own, keep a
// prior over muscle combinations from the face's presets (PresetPrior): an expression the
// presets know costs little, a combination they never make must be asked for by the markers.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "ik/ik_solver.h"
#include "muscle/presets.h"
#include "util/json_util.h"

namespace facecap {

struct PerformerModel {
  std::string face;                       // the face it was fitted for (FaceModel::name)
  std::vector<std::string> marker_names;  // the face's markers, in its order
  std::vector<std::string> dof_names;     // FaceModel::DofNames()
  Eigen::MatrixXd correction;             // C: (3 · markers) × DOFs, model units per DOF unit
  Eigen::VectorXd gain;                   // g_k (1: the model's own motion)
  Eigen::VectorXd take_min, take_max;     // each DOF's range over the calibration take
  double muscle_prior_mm2 = 0.0;          // the IK's muscle prior for this performer (IkOptions)
  // The prior's shape: along the face's presets (PresetPrior, with `prior_along`), or the same
  // for every muscle (IkOptions::muscle_prior_mm2).
  bool preset_prior = false;
  double prior_along = 10.0;
  // The face model alone explained the calibration take (PerformerFitOptions::explained_mm):
  // the correction is zero.
  bool explained_by_face = false;
  // What the fit saw (for the summary and the file; not used by the solve).
  std::string source;
  int frames = 0;
  double residual_mm_median_before = 0.0, residual_mm_p95_before = 0.0;
  double residual_mm_median_after = 0.0, residual_mm_p95_after = 0.0;
  // Frames of the take with a DOF pinned at a bound (CountPinned), without and with the model: a
  // model is kept when it explains more of the motion or when it frees the bounds.
  double pinned_fraction_before = 0.0, pinned_fraction_after = 0.0;

  bool empty() const { return correction.size() == 0; }
  // Throws InputError when the model was made for another face or other markers, naming which.
  void CheckFor(const FaceModel& face, const std::vector<MarkerBinding>& bindings, const std::string& where) const;

  // A summary's account of the model: where it came from (`from`), the gains it fitted, its five
  // largest corrections (mm over the take) and the residual without it.
  Json SummaryJson(const std::string& from) const;

  // docs/formats.md "Performer file".
  Json ToJson(double mm_per_unit) const;
  static PerformerModel FromJson(const std::string& text, const std::string& source);
  void Save(const std::filesystem::path& path, double mm_per_unit) const;
  static PerformerModel Load(const std::filesystem::path& path);
};

struct PerformerFitOptions {
  int iterations = 8;  // alternations of (solve every frame, refit C)
  // A muscle's cost at its full range during the first solve, in mm² of marker residual: the
  // first pass explains motion with the jaw and with muscles that clearly fit it, so that motion
  // no muscle of the model makes is left in the residual, where the local terms can take it.
  double first_pass_muscle_prior_mm2 = 25.0;
  // A muscle's cost at its full range in the later solves and in the performer's (mm²); with
  // `presets`, off every preset (PresetPrior), else for every muscle alike.
  double muscle_prior_mm2 = 16.0;
  const ExpressionPresets* presets = nullptr;  // not owned; null: the same prior for every muscle
  double prior_along = 10.0;
  // Ridge of the local terms, in frames at a DOF's full range: a DOF the take drives little
  // learns little.
  double ridge_frames = 20.0;
  // A DOF takes terms only at markers within this distance (mm) of a vertex it moves.
  double reach_mm = 15.0;
  // A DOF whose take quantile `gain_quantile` (or 1 − it, towards a lower bound that is not its
  // rest) lies beyond `gain_fill` of its range from rest grows its gain towards what brings it
  // there, by at most `gain_step` a pass and to at most `max_gain`.
  double gain_quantile = 0.98;
  double gain_fill = 0.9;
  double max_gain = 3.0;
  double gain_step = 1.5;  // the most a gain grows in one pass
  // A take the face model alone solves with a median IK residual of at most `explained_mm` and a
  // 95th percentile of at most `explained_p95_mm` is the face's own: no frame shows motion the
  // model cannot make beyond the sensor's noise, and no correction is fitted (a DOF the markers
  // cannot tell from another may still drift to a bound there: that is the markers' ambiguity,
  // not the performer's).
  double explained_mm = 0.5;
  double explained_p95_mm = 0.75;
  // A fitted model is kept only when it lowers the median or the 95th-percentile residual by
  // `min_improvement` (a fraction), or the fraction of pinned frames by `min_pinned_drop` and at
  // least by half; otherwise the take is the face's own (its residual is noise, which no
  // correction should learn).
  double min_improvement = 0.2;
  double min_pinned_drop = 0.05;
  void Validate() const;  // throws InputError
};

// Goals of one take: per frame 3 × markers (model units) and which markers were measured.
struct TakeGoals {
  std::vector<Eigen::Matrix3Xd> goals;
  std::vector<std::vector<bool>> valid;
};

// Fits the performer model of `take` for `solver`'s face and markers, solving each frame with
// `ik` (warm-started from the previous frame). Throws InputError for a take with too few frames
// or a marker never measured. `solver` is used as given (its own performer model is ignored).
PerformerModel FitPerformer(const IkSolver& solver, const TakeGoals& take, const IkOptions& ik,
                            const PerformerFitOptions& options, const std::string& source);

// Solves every frame of `take` (warm-started, in order) with `performer` (may be empty):
// the DOFs per frame and each frame's RMS residual in mm.
struct TakeSolve {
  std::vector<Eigen::VectorXd> dofs;
  std::vector<double> residual_mm;
};
TakeSolve SolveTake(const IkSolver& solver, const TakeGoals& take, const IkOptions& ik,
                    const PerformerModel* performer);

// A prior over muscle combinations from the face's presets (in the spirit of the local models of
// Chai et al. 2003, learned here from the presets rather than a motion database): in units of
// the muscles' ranges, z = φ / range, the cost is cost_mm2 · zᵀ (I + along · Σ_i û_i û_iᵀ)⁻¹ z,
// û_i the unit direction of preset i's muscles. A muscle at its full range off every preset
// costs cost_mm2 of marker residual; the same along a preset (a smile's two zygomatics) about
// `along` + 1 times less, so an expression the presets know is barely shrunk while a combination
// they never make (a sneer while the jaw opens) must be asked for by the markers. The jaw, the
// gaze and the blinks are free (zero rows and columns).
DofPrior PresetPrior(const FaceModel& face, const ExpressionPresets& presets, double cost_mm2, double along = 10.0);

// Frames whose DOFs sit on a bound other than their rest value (a muscle relaxed at 0 is at rest,
// not pinned): within `tolerance` of the DOF's range. The measure of a solve forced against the
// face's limits (docs/accuracy.md). The blinks are not counted: the IK does not solve them, and a
// closed lid is a blink.
struct PinnedReport {
  double fraction = 0.0;                                // frames with any DOF pinned
  std::vector<std::pair<std::string, double>> per_dof;  // DOFs pinned in any frame: their fraction
};
PinnedReport CountPinned(const FaceModel& face, const std::vector<Eigen::VectorXd>& dofs, double tolerance = 1e-3);

}  // namespace facecap
