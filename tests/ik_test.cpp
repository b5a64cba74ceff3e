// Inverse kinematics on noise-free and noisy synthetic targets made by the forward model from
// known DOFs (method.md §8), on both faces.
#include "ik/ik_solver.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <random>

#include "muscle/face_io.h"
#include "test_faces.h"
#include "util/error.h"

namespace facecap {
namespace {

constexpr double kExactResidual = 1e-6;  // model units (issue: ≤ 1e-6)
constexpr double kFdStep = 1e-6;
constexpr double kFdTol = 1e-5;
constexpr double kTemporalWeight = 0.02;

Eigen::VectorXd RandomDofs(const FaceModel& face, std::mt19937* rng, double lo = 0.1, double hi = 0.6) {
  std::uniform_real_distribution<double> u(lo, hi);
  const std::vector<Dof> info = face.Dofs();
  Eigen::VectorXd d = face.NeutralDofs();
  for (int i = 0; i <= face.JawDof(); ++i) d[i] = info[i].min + u(*rng) * (info[i].max - info[i].min);
  return d;
}

class IkOnFace : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    loaded_ = std::make_unique<LoadedFace>(LoadTestFace(GetParam()));
    deformer_ = std::make_unique<FaceDeformer>(&loaded_->face);
    solver_ = std::make_unique<IkSolver>(deformer_.get(), BindMarkers(*deformer_, loaded_->face.rig.markers));
  }
  const FaceModel& face() const { return loaded_->face; }
  std::unique_ptr<LoadedFace> loaded_;
  std::unique_ptr<FaceDeformer> deformer_;
  std::unique_ptr<IkSolver> solver_;
};

TEST_P(IkOnFace, BindingsHoldTheDofsThatMoveEachMarker) {
  const std::vector<Dof> info = face().Dofs();
  for (const MarkerBinding& b : solver_->bindings()) {
    std::mt19937 rng(2);
    const Eigen::Matrix3Xd jac = deformer_->VertexJacobian(RandomDofs(face(), &rng), b.vertex);
    for (int k = 0; k < face().DofCount(); ++k) {
      if (info[static_cast<size_t>(k)].type == DofType::kLid) continue;  // never bound (IkLids below)
      const bool listed = std::find(b.dofs.begin(), b.dofs.end(), k) != b.dofs.end();
      if (jac.col(k).norm() > 0.0) {
        EXPECT_TRUE(listed) << b.name << " dof " << k;
      }
    }
  }
}

TEST_P(IkOnFace, DampedLeastSquaresReachesExactTargetsAndBeatsTranspose) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::VectorXd truth = RandomDofs(face(), &rng);
    // DOFs no marker can feel (GeoFace's secondary frontalis) are left at rest in the truth: no
    // solver can recover them, and the mesh comparison below would only measure that.
    for (int k : solver_->Analyse(truth).unobserved) truth[k] = 0.0;
    const Eigen::Matrix3Xd goals = solver_->MarkerPositions(truth);
    IkOptions dls;
    Eigen::VectorXd solved;
    const IkSummary s = solver_->Solve(goals, {}, face().NeutralDofs(), dls, &solved);
    EXPECT_LE(s.residual, kExactResidual) << s.BriefReport();

    IkOptions transpose;
    transpose.method = IkMethod::kJacobianTranspose;
    transpose.max_iterations = 200;
    Eigen::VectorXd solved_t;
    const IkSummary st = solver_->Solve(goals, {}, face().NeutralDofs(), transpose, &solved_t);
    EXPECT_LE(s.residual, st.residual) << st.BriefReport();
    EXPECT_LT(st.residual, st.initial_residual) << "the transpose method must make progress";
    RecordProperty("transpose_residual_" + std::to_string(trial), std::to_string(st.residual));

    // Every DOF the markers observe (not unobserved, not ambiguous) is recovered.
    const Observability obs = solver_->Analyse(truth);
    for (int k = 0; k < face().DofCount(); ++k) {
      const bool unobservable = std::count(obs.unobserved.begin(), obs.unobserved.end(), k) +
                                    std::count(obs.ambiguous.begin(), obs.ambiguous.end(), k) >
                                0;
      if (!unobservable) {
        EXPECT_NEAR(solved[k], truth[k], 1e-5) << face().Dofs()[k].name;
      }
    }
    // Whole-mesh error against the true deformed face: small, and no worse than the transpose.
    Eigen::Matrix3Xd p_true, p_dls, p_t;
    deformer_->Deform(truth, &p_true);
    deformer_->Deform(solved, &p_dls);
    deformer_->Deform(solved_t, &p_t);
    const double rms_dls = std::sqrt((p_true - p_dls).colwise().squaredNorm().mean()) * face().mm_per_unit;
    const double rms_t = std::sqrt((p_true - p_t).colwise().squaredNorm().mean()) * face().mm_per_unit;
    EXPECT_LT(rms_dls, 1.0) << "mesh RMS (mm)";
    EXPECT_LE(rms_dls, rms_t + 1e-9);
  }
}

TEST_P(IkOnFace, ObservabilityNamesWhatThirteenMarkersCannotSee) {
  std::mt19937 rng(3);
  const Observability obs = solver_->Analyse(RandomDofs(face(), &rng));
  // Gaze never moves the skin.
  if (face().HasGaze()) {
    EXPECT_NE(std::find(obs.unobserved.begin(), obs.unobserved.end(), face().GazeYawDof()), obs.unobserved.end());
  }
  EXPECT_LE(obs.rank, 3 * static_cast<int>(face().rig.markers.size()));
  EXPECT_GT(obs.rank, 10);
  // Rank + null space account for every observed DOF.
  EXPECT_LE(obs.rank + static_cast<int>(obs.unobserved.size()), face().DofCount());
}

TEST_P(IkOnFace, AlikeDofsAreThePairsWhoseMarkerMotionsAreParallel) {
  const Eigen::VectorXd neutral = face().NeutralDofs();
  const Observability obs = solver_->Analyse(neutral);
  // Brute force over every pair of observed DOFs, from the Jacobian scaled by the ranges.
  const Eigen::MatrixXd jac = solver_->MarkerJacobian(neutral);
  const std::vector<Dof> info = face().Dofs();
  size_t expected = 0;
  for (int a = 0; a < face().DofCount(); ++a) {
    for (int b = a + 1; b < face().DofCount(); ++b) {
      const Eigen::VectorXd ca = jac.col(a) * (info[a].max - info[a].min),
                            cb = jac.col(b) * (info[b].max - info[b].min);
      if (ca.norm() == 0.0 || cb.norm() == 0.0) continue;
      const double cosine = ca.dot(cb) / (ca.norm() * cb.norm());
      if (std::abs(cosine) < 0.95) continue;
      ++expected;
      const auto it = std::find_if(obs.alike.begin(), obs.alike.end(),
                                   [&](const Observability::AlikePair& p) { return p.a == a && p.b == b; });
      ASSERT_NE(it, obs.alike.end()) << info[a].name << " ~ " << info[b].name;
      EXPECT_NEAR(it->cosine, cosine, 1e-12);
    }
  }
  EXPECT_EQ(obs.alike.size(), expected);
  for (size_t i = 1; i < obs.alike.size(); ++i) {
    EXPECT_GE(std::abs(obs.alike[i - 1].cosine), std::abs(obs.alike[i].cosine));
  }
}

TEST_P(IkOnFace, BlinksAreNeverSolvedFromTheMarkers) {
  const std::vector<Dof> info = face().Dofs();
  for (const MarkerBinding& b : solver_->bindings()) {
    for (int k : b.dofs) EXPECT_NE(info[static_cast<size_t>(k)].type, DofType::kLid) << b.name;
  }
  std::mt19937 rng(21);
  const Eigen::VectorXd truth = RandomDofs(face(), &rng);
  const Observability obs = solver_->Analyse(truth);
  const Eigen::Matrix3Xd goals = solver_->MarkerPositions(truth);
  Eigen::VectorXd previous = face().NeutralDofs();
  for (int e = 0; e < static_cast<int>(face().rig.eyes.size()); ++e) {
    if (face().LidDof(e) < 0) continue;
    previous[face().LidDof(e)] = 0.25 + 0.5 * e;
    EXPECT_NE(std::find(obs.unobserved.begin(), obs.unobserved.end(), face().LidDof(e)), obs.unobserved.end());
  }
  for (IkMethod method : {IkMethod::kJacobianTranspose, IkMethod::kDampedLeastSquares}) {
    IkOptions o;
    o.method = method;
    Eigen::VectorXd out;
    solver_->Solve(goals, {}, previous, o, &out);
    for (int e = 0; e < static_cast<int>(face().rig.eyes.size()); ++e) {
      if (face().LidDof(e) >= 0) {
        EXPECT_EQ(out[face().LidDof(e)], previous[face().LidDof(e)]);
      }
    }
  }
}

// Even a sticker that a lid moves leaves the blink and the gaze (which the lid follows) to the
// images: the IK holds them and the marker's model position follows them.
TEST(IkLids, AStickerOnALidDoesNotMakeTheBlinkOrTheGazeSolved) {
  LoadedFace loaded = LoadFace("default");
  FaceModel& face = loaded.face;
  ASSERT_TRUE(face.HasLids());
  const int blink = face.LidDof(0), pitch = face.GazePitchDof();
  face.rig.markers.push_back({"lid_sticker", face.rig.eyes[0].lid.upper, MarkerRole::kExpression});
  const FaceDeformer deformer(&face);
  const IkSolver solver(&deformer, BindMarkers(deformer, face.rig.markers));
  const MarkerBinding& b = solver.bindings().back();
  const std::vector<int> moving = deformer.VertexDofs(b.vertex);
  for (int k : {blink, pitch}) {
    EXPECT_EQ(std::count(moving.begin(), moving.end(), k), 1);
    EXPECT_EQ(std::count(b.dofs.begin(), b.dofs.end(), k), 0);
  }
  Eigen::VectorXd truth = face.NeutralDofs();
  truth[blink] = 0.6;
  truth[pitch] = -0.15;
  const Observability obs = solver.Analyse(truth);
  for (int k : {blink, pitch}) {
    EXPECT_NE(std::find(obs.unobserved.begin(), obs.unobserved.end(), k), obs.unobserved.end());
  }
  const Eigen::Matrix3Xd goals = solver.MarkerPositions(truth);
  for (const double held : {0.6, 0.0}) {
    Eigen::VectorXd previous = face.NeutralDofs();
    previous[blink] = held;
    previous[pitch] = held == 0.6 ? -0.15 : 0.0;
    Eigen::VectorXd out;
    const IkSummary s = solver.Solve(goals, {}, previous, IkOptions{}, &out);
    EXPECT_EQ(out[blink], held);
    EXPECT_EQ(out[pitch], previous[pitch]);
    if (held == 0.6) {
      EXPECT_LE(s.residual, kExactResidual) << s.BriefReport();
    }
  }
}

TEST(IkObservability, ADuplicatedMuscleCannotBeToldApartFromItsTwin) {
  LoadedFace loaded = LoadFace("default");
  Muscle twin = loaded.face.rig.muscles[0];
  twin.name = "twin";
  twin.mirror.clear();
  loaded.face.rig.muscles.insert(loaded.face.rig.muscles.begin() + 1, twin);
  const FaceDeformer deformer(&loaded.face);
  const IkSolver solver(&deformer, BindMarkers(deformer, loaded.face.rig.markers));
  const Observability obs = solver.Analyse(loaded.face.NeutralDofs());
  ASSERT_FALSE(obs.alike.empty());
  EXPECT_EQ(obs.alike[0].a, 0);
  EXPECT_EQ(obs.alike[0].b, 1);
  EXPECT_NEAR(obs.alike[0].cosine, 1.0, 1e-12);
}

TEST_P(IkOnFace, JacobianMatchesFiniteDifferencesAtMarkers) {
  std::mt19937 rng(11);
  const Eigen::VectorXd dofs = RandomDofs(face(), &rng, 0.2, 0.5);
  for (const MarkerBinding& b : solver_->bindings()) {
    const Eigen::Matrix3Xd jac = deformer_->VertexJacobian(dofs, b.vertex);
    for (int k = 0; k < face().DofCount(); ++k) {
      Eigen::VectorXd hi = dofs, lo = dofs;
      hi[k] += kFdStep;
      lo[k] -= kFdStep;
      const Eigen::Vector3d fd =
          (deformer_->DeformVertex(hi, b.vertex) - deformer_->DeformVertex(lo, b.vertex)) / (2 * kFdStep);
      EXPECT_LE((fd - jac.col(k)).norm(), kFdTol * std::max(1.0, fd.norm()))
          << b.name << " / " << face().Dofs()[k].name;
    }
  }
}

TEST_P(IkOnFace, BoundsAreNeverViolated) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 30.0 / face().mm_per_unit);
  const std::vector<Dof> info = face().Dofs();
  for (IkMethod method : {IkMethod::kJacobianTranspose, IkMethod::kDampedLeastSquares}) {
    for (int trial = 0; trial < 4; ++trial) {
      Eigen::Matrix3Xd goals = solver_->MarkerPositions(face().NeutralDofs());
      for (Eigen::Index j = 0; j < goals.cols(); ++j) goals.col(j) += Eigen::Vector3d(n(rng), n(rng), n(rng));
      IkOptions o;
      o.method = method;
      o.max_iterations = 60;
      Eigen::VectorXd out;
      solver_->Solve(goals, {}, face().NeutralDofs(), o, &out);
      for (int k = 0; k < face().DofCount(); ++k) {
        EXPECT_GE(out[k], info[k].min) << info[k].name;
        EXPECT_LE(out[k], info[k].max) << info[k].name;
      }
    }
  }
}

TEST_P(IkOnFace, LostMarkersNanGoalsAndNoMarkersAreDefined) {
  std::mt19937 rng(9);
  const Eigen::VectorXd truth = RandomDofs(face(), &rng);
  Eigen::Matrix3Xd goals = solver_->MarkerPositions(truth);
  const Eigen::VectorXd previous = face().NeutralDofs();
  // All lost: DOFs stay as they were.
  Eigen::VectorXd out;
  IkSummary s = solver_->Solve(goals, std::vector<bool>(goals.cols(), false), previous, {}, &out);
  EXPECT_EQ(s.markers_used, 0);
  EXPECT_EQ(s.termination, IkTermination::kNoUsableMarker);
  EXPECT_NE(s.BriefReport().find("no usable marker"), std::string::npos) << s.BriefReport();
  EXPECT_TRUE(out.isApprox(previous));
  // A NaN goal is skipped like a lost marker; the rest still solve.
  goals(0, 5) = std::nan("");
  s = solver_->Solve(goals, {}, previous, {}, &out);
  EXPECT_EQ(s.markers_used, static_cast<int>(goals.cols()) - 1);
  EXPECT_TRUE(out.allFinite());
  EXPECT_LE(s.residual, kExactResidual);
  // A NaN warm start is bad input.
  Eigen::VectorXd bad = previous;
  bad[0] = std::nan("");
  EXPECT_THROW(solver_->Solve(goals, {}, bad, {}, &out), InputError);
}

TEST_P(IkOnFace, TemporalTermReducesJitterWithoutLag) {
  // A still face with noisy goals, then a step to another expression.
  std::mt19937 rng(21);
  std::normal_distribution<double> noise(0.0, 0.5 / face().mm_per_unit);  // σ = 0.5 mm
  Eigen::VectorXd a = RandomDofs(face(), &rng, 0.2, 0.3);
  Eigen::VectorXd b = RandomDofs(face(), &rng, 0.5, 0.6);
  for (int k : solver_->Analyse(a).unobserved) a[k] = b[k] = 0.0;  // as above: nobody sees them
  const int frames = 60, step_at = 40;
  auto run = [&](double lambda_t, std::vector<Eigen::VectorXd>* out) {
    std::mt19937 local(99);
    Eigen::VectorXd prev = face().NeutralDofs();
    for (int f = 0; f < frames; ++f) {
      Eigen::Matrix3Xd goals = solver_->MarkerPositions(f < step_at ? a : b);
      for (Eigen::Index j = 0; j < goals.cols(); ++j) {
        goals.col(j) += Eigen::Vector3d(noise(local), noise(local), noise(local));
      }
      IkOptions o;
      o.lambda_temporal = lambda_t;
      Eigen::VectorXd phi;
      solver_->Solve(goals, {}, prev, o, &phi);
      out->push_back(phi);
      prev = phi;
    }
  };
  const double lambda_t = kTemporalWeight;
  std::vector<Eigen::VectorXd> plain, damped;
  run(0.0, &plain);
  run(lambda_t, &damped);
  // Jitter: mean over observable DOFs of the std over the still stretch (frames 10..39),
  // measured through the mesh so ambiguous DOF combinations do not count.
  auto jitter = [&](const std::vector<Eigen::VectorXd>& seq) {
    Eigen::Matrix3Xd mean = Eigen::Matrix3Xd::Zero(3, face().VertexCount()), p;
    for (int f = 10; f < step_at; ++f) {
      deformer_->Deform(seq[f], &p);
      mean += p;
    }
    mean /= (step_at - 10);
    double sum = 0.0;
    for (int f = 10; f < step_at; ++f) {
      deformer_->Deform(seq[f], &p);
      sum += (p - mean).colwise().squaredNorm().mean();
    }
    return std::sqrt(sum / (step_at - 10));
  };
  const double j_plain = jitter(plain), j_damped = jitter(damped);
  RecordProperty("jitter_plain", std::to_string(j_plain));
  RecordProperty("jitter_damped", std::to_string(j_damped));
  std::cout << GetParam() << ": mesh jitter (model units) " << j_plain << " -> " << j_damped << " (lambda_t "
            << lambda_t << ")\n";
  EXPECT_LT(j_damped, 0.8 * j_plain);
  // Lag: one frame after the step the mesh has covered at least half of the step.
  Eigen::Matrix3Xd pa, pb, p1;
  deformer_->Deform(a, &pa);
  deformer_->Deform(b, &pb);
  deformer_->Deform(damped[step_at + 1], &p1);
  const double covered = 1.0 - (p1 - pb).norm() / (pa - pb).norm();
  std::cout << GetParam() << ": step covered one frame after it: " << covered << "\n";
  EXPECT_GT(covered, 0.5) << "temporal term lags more than one frame";
}

TEST_P(IkOnFace, AMarkerOnAVertexNoDofMovesIsHarmless) {
  // The vertex farthest behind the face: no muscle reaches it and the jaw does not move it.
  int back = 0;
  for (int v = 0; v < face().VertexCount(); ++v) {
    if (face().neutral(2, v) < face().neutral(2, back)) back = v;
  }
  ASSERT_TRUE(deformer_->VertexDofs(back).empty());
  std::vector<MarkerSpec> specs = face().rig.markers;
  specs.push_back({"back_of_head", back, MarkerRole::kExpression});
  const IkSolver solver(deformer_.get(), BindMarkers(*deformer_, specs));
  EXPECT_TRUE(solver.bindings().back().dofs.empty());
  std::mt19937 rng(13);
  const Eigen::VectorXd truth = RandomDofs(face(), &rng);
  Eigen::Matrix3Xd goals = solver.MarkerPositions(truth);
  goals.col(goals.cols() - 1) += Eigen::Vector3d(1.0, 1.0, 1.0);  // unreachable by any DOF
  for (IkMethod method : {IkMethod::kJacobianTranspose, IkMethod::kDampedLeastSquares}) {
    IkOptions o;
    o.method = method;
    Eigen::VectorXd out;
    const IkSummary s = solver.Solve(goals, {}, face().NeutralDofs(), o, &out);
    EXPECT_TRUE(out.allFinite()) << IkMethodName(method);
    if (method == IkMethod::kDampedLeastSquares) {
      EXPECT_NEAR(s.max_marker_residual, std::sqrt(3.0), 1e-3) << "only the dead marker keeps a residual";
    }
  }
  // Alone, it leaves the DOFs where they were and says why.
  const IkSolver lonely(deformer_.get(), BindMarkers(*deformer_, {specs.back()}));
  Eigen::VectorXd out;
  const IkSummary s = lonely.Solve(goals.rightCols(1), {}, face().NeutralDofs(), {}, &out);
  EXPECT_TRUE(out.isApprox(face().NeutralDofs()));
  EXPECT_EQ(s.termination, IkTermination::kNoDofMoves) << IkTerminationMessage(s.termination);
}

INSTANTIATE_TEST_SUITE_P(Faces, IkOnFace, ::testing::Values("geoface", "default"));

}  // namespace
}  // namespace facecap
