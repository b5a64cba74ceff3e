// IK per frame (method.md §8) on the same targets for both solvers, and RBF fit/evaluation
// (method.md §7) and personalisation. Targets (issue 3): the damped least-squares solver reaches
// the transpose method's 200-iteration residual in ≤ 1/10 of its time and takes ≤ 50 µs per
// frame for 13 markers.
#include <benchmark/benchmark.h>

#include <map>
#include <random>

#include "ik/ik_solver.h"
#include "ik/performer.h"
#include "muscle/face_io.h"
#include "muscle/personalise.h"
#include "rbf/rbf.h"

namespace facecap {
namespace {

struct IkFixture {
  LoadedFace loaded;
  std::unique_ptr<FaceDeformer> deformer;
  std::unique_ptr<IkSolver> solver;
  std::vector<Eigen::VectorXd> truth;   // a smooth performance
  std::vector<Eigen::Matrix3Xd> goals;  // its marker positions

  explicit IkFixture(const std::string& face) : loaded(LoadFace(face)) {
    deformer = std::make_unique<FaceDeformer>(&loaded.face);
    solver = std::make_unique<IkSolver>(deformer.get(), BindMarkers(*deformer, loaded.face.rig.markers));
    const Script perf = ExpressionPerformance(loaded.face, loaded.presets, {}, 0.5, 0.2);
    const std::vector<int> map = MapScriptDofs(perf, loaded.face.DofNames());
    for (double t = 0.0; t < perf.Duration(); t += 1.0 / 60.0) {
      truth.push_back(SampleFaceDofs(perf, map, loaded.face.DofCount(), t));
      goals.push_back(solver->MarkerPositions(truth.back()));
    }
  }
};

IkFixture& Fixture(const std::string& face) {
  static std::map<std::string, std::unique_ptr<IkFixture>> fixtures;
  auto& f = fixtures[face];
  if (!f) f = std::make_unique<IkFixture>(face);
  return *f;
}

// One frame of a 60 fps performance, warm-started from the previous frame's solution.
void RunSequence(benchmark::State& state, const std::string& face, const IkOptions& options) {
  IkFixture& f = Fixture(face);
  Eigen::VectorXd previous = f.loaded.face.NeutralDofs(), dofs;
  size_t frame = 0;
  double residual = 0.0;
  for (auto _ : state) {
    const IkSummary s = f.solver->Solve(f.goals[frame], {}, previous, options, &dofs);
    residual += s.residual_mm;
    previous = dofs;
    frame = (frame + 1) % f.goals.size();
    benchmark::DoNotOptimize(dofs.data());
  }
  state.counters["residual_mm"] = residual / static_cast<double>(state.iterations());
}

void BM_IkSolve(benchmark::State& state, const std::string& face) { RunSequence(state, face, IkOptions{}); }
void BM_IkSolve_Baseline(benchmark::State& state, const std::string& face) {
  IkOptions o;
  o.method = IkMethod::kJacobianTranspose;
  o.max_iterations = 200;
  RunSequence(state, face, o);
}

// From neutral to one apex, stopping as soon as the transpose method's 200-iteration residual
// is reached (that residual is measured first, outside the timing).
void BM_IkToTransposeResidual(benchmark::State& state, const std::string& face) {
  IkFixture& f = Fixture(face);
  const Eigen::Matrix3Xd& goals = f.goals[f.goals.size() / 3];
  IkOptions t;
  t.method = IkMethod::kJacobianTranspose;
  t.max_iterations = 200;
  Eigen::VectorXd dofs;
  const IkSummary ts = f.solver->Solve(goals, {}, f.loaded.face.NeutralDofs(), t, &dofs);
  IkOptions o;
  o.tolerance = ts.residual;
  double residual = 0.0;
  for (auto _ : state) {
    residual = f.solver->Solve(goals, {}, f.loaded.face.NeutralDofs(), o, &dofs).residual;
  }
  state.counters["residual"] = residual;
  state.counters["transpose_residual"] = ts.residual;
}
void BM_IkToTransposeResidual_Baseline(benchmark::State& state, const std::string& face) {
  IkFixture& f = Fixture(face);
  const Eigen::Matrix3Xd& goals = f.goals[f.goals.size() / 3];
  IkOptions t;
  t.method = IkMethod::kJacobianTranspose;
  t.max_iterations = 200;
  Eigen::VectorXd dofs;
  for (auto _ : state) f.solver->Solve(goals, {}, f.loaded.face.NeutralDofs(), t, &dofs);
}

Eigen::Matrix3Xd RandomPoints(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-80.0, 80.0);
  Eigen::Matrix3Xd p(3, n);
  for (int i = 0; i < n; ++i) p.col(i) = Eigen::Vector3d(u(rng), u(rng), u(rng));
  return p;
}

void BM_RbfFit(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Eigen::Matrix3Xd c = RandomPoints(n, 1), v = RandomPoints(n, 2);
  for (auto _ : state) benchmark::DoNotOptimize(RbfMap::Fit(c, v));
}
// Baseline: the same system solved by a full-pivoting LU (the robust textbook choice).
void BM_RbfFit_Baseline(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Eigen::Matrix3Xd c = RandomPoints(n, 1), v = RandomPoints(n, 2);
  for (auto _ : state) {
    Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n + 4, n + 4);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) a(i, j) = (c.col(i) - c.col(j)).norm();
      a(i, n) = a(n, i) = 1.0;
      a.block<1, 3>(i, n + 1) = c.col(i).transpose();
      a.block<3, 1>(n + 1, i) = c.col(i);
    }
    Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n + 4, 3);
    rhs.topRows(n) = v.transpose();
    benchmark::DoNotOptimize(Eigen::MatrixXd(a.fullPivLu().solve(rhs)));
  }
}
BENCHMARK(BM_RbfFit)->Arg(13)->Arg(60);
BENCHMARK(BM_RbfFit_Baseline)->Arg(13)->Arg(60);

void BM_RbfEvaluate(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const RbfMap map = RbfMap::Fit(RandomPoints(n, 1), RandomPoints(n, 2));
  const Eigen::Vector3d x(1.0, 2.0, 3.0);
  for (auto _ : state) benchmark::DoNotOptimize(map.Evaluate(x));
}
BENCHMARK(BM_RbfEvaluate)->Arg(13)->Arg(60);

void BM_PersonaliseDefaultHead(benchmark::State& state) {
  static const LoadedFace loaded = LoadFace("default");
  std::vector<std::string> names;
  for (const auto& [name, v] : loaded.face.landmarks) names.push_back(name);
  const std::vector<int> vertices = ResolveLandmarkNames(loaded.face, names);
  Eigen::Matrix3Xd subject(3, static_cast<Eigen::Index>(vertices.size()));
  for (size_t i = 0; i < vertices.size(); ++i) {
    subject.col(static_cast<Eigen::Index>(i)) = loaded.face.neutral.col(vertices[i]) * 1.05;
  }
  for (auto _ : state) {
    benchmark::DoNotOptimize(PersonaliseFace(loaded.face, vertices, subject, "mm", 1.0));
  }
}
BENCHMARK(BM_PersonaliseDefaultHead)->Unit(benchmark::kMillisecond);

// Performer calibration (ik/performer.h) of a 30 s take at 60 frames/s against the plain solve of
// the same take (the baseline): target ≤ 2 s on one core. The take is the expression
// performance repeated, with an upper lip that rises as the jaw opens (motion the model lacks).
TakeGoals ThirtySecondTake(const IkFixture& f) {
  TakeGoals take;
  const int lip = [&] {
    for (size_t j = 0; j < f.solver->bindings().size(); ++j) {
      if (f.solver->bindings()[j].name == "upper_lip") return static_cast<int>(j);
    }
    return 0;
  }();
  const int jaw = f.loaded.face.JawDof();
  for (int i = 0; i < 1800; ++i) {
    const size_t k = static_cast<size_t>(i) % f.goals.size();
    Eigen::Matrix3Xd g = f.goals[k];
    g.col(lip) += f.truth[k][jaw] * Eigen::Vector3d(0, 5.0, 4.0) / f.loaded.face.mm_per_unit;
    take.goals.push_back(g);
    take.valid.emplace_back(g.cols(), true);
  }
  return take;
}

void BM_PerformerFit(benchmark::State& state) {
  IkFixture& f = Fixture("default");
  const TakeGoals take = ThirtySecondTake(f);
  PerformerFitOptions options;
  options.explained_mm = 0.0;           // every pass runs, whatever the take's residual
  options.presets = &f.loaded.presets;  // the prior import and process use
  for (auto _ : state) benchmark::DoNotOptimize(FitPerformer(*f.solver, take, IkOptions{}, options, "bench"));
}
BENCHMARK(BM_PerformerFit)->Unit(benchmark::kMillisecond);

void BM_PerformerFit_Baseline(benchmark::State& state) {
  IkFixture& f = Fixture("default");
  const TakeGoals take = ThirtySecondTake(f);
  for (auto _ : state) benchmark::DoNotOptimize(SolveTake(*f.solver, take, IkOptions{}, nullptr));
}
BENCHMARK(BM_PerformerFit_Baseline)->Unit(benchmark::kMillisecond);

const bool kRegistered = [] {
  for (const std::string face : {"geoface", "default"}) {
    benchmark::RegisterBenchmark(("BM_IkSolve/" + face).c_str(), BM_IkSolve, face)->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("BM_IkSolve_Baseline/" + face).c_str(), BM_IkSolve_Baseline, face)
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("BM_IkToTransposeResidual/" + face).c_str(), BM_IkToTransposeResidual, face)
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("BM_IkToTransposeResidual_Baseline/" + face).c_str(),
                                 BM_IkToTransposeResidual_Baseline, face)
        ->Unit(benchmark::kMicrosecond);
  }
  return true;
}();

}  // namespace
}  // namespace facecap
