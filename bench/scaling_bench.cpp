// How the cost grows (issue: performance report):
//   BM_ScaleMarkers/N    the solver stages of one 60 fps frame — RBF evaluation (marker space →
//                        the face's marker vertices) and IK (damped least squares) — with N
//                        markers (13, 30, 60, 120) spread over the default head's front by
//                        farthest-point sampling
//   BM_ScaleImage/W      full-frame marker detection on a stereo pair of the synthetic performer
//                        at 640×480, 1280×720 and 1920×1080 (focal length scaled with the width,
//                        so the face covers the same part of the image)
// The vertex-count axis is BM_ForwardModel/{geoface,default} in forward_model_bench.
#include <benchmark/benchmark.h>

#include <map>

#include "ik/ik_solver.h"
#include "muscle/face_io.h"
#include "muscle/presets.h"
#include "rbf/rbf.h"
#include "synth/performer.h"
#include "tracking/blob_detector.h"

namespace facecap {
namespace {

const LoadedFace& Face() {
  static const LoadedFace face = LoadFace("default");
  return face;
}

// N vertices of the face's front (normal toward the viewer), the existing markers first, then
// farthest-point sampling.
std::vector<MarkerSpec> SpreadMarkers(int n) {
  const FaceModel& face = Face().face;
  std::vector<MarkerSpec> markers = face.rig.markers;
  const Eigen::Matrix3Xd& p = face.neutral;
  const double z_front = p.row(2).maxCoeff() - 0.45 * (p.row(2).maxCoeff() - p.row(2).minCoeff());
  std::vector<double> nearest(static_cast<size_t>(p.cols()), 1e300);
  auto take = [&](int v) {
    for (Eigen::Index k = 0; k < p.cols(); ++k) {
      nearest[k] = std::min(nearest[k], (p.col(k) - p.col(v)).squaredNorm());
    }
  };
  for (const MarkerSpec& m : markers) take(m.vertex);
  while (static_cast<int>(markers.size()) < n) {
    int best = -1;
    for (Eigen::Index k = 0; k < p.cols(); ++k) {
      if (p(2, k) < z_front) continue;
      if (best < 0 || nearest[k] > nearest[best]) best = static_cast<int>(k);
    }
    markers.push_back({"m" + std::to_string(markers.size()), best, MarkerRole::kExpression});
    take(best);
  }
  markers.resize(static_cast<size_t>(n));
  return markers;
}

struct SolverFixture {
  std::unique_ptr<FaceDeformer> deformer;
  std::unique_ptr<IkSolver> solver;
  RbfMap map;
  std::vector<Eigen::Matrix3Xd> goals;
};

SolverFixture& Solver(int n) {
  static std::map<int, std::unique_ptr<SolverFixture>> all;
  auto& f = all[n];
  if (f) return *f;
  f = std::make_unique<SolverFixture>();
  const LoadedFace& face = Face();
  f->deformer = std::make_unique<FaceDeformer>(&face.face);
  f->solver = std::make_unique<IkSolver>(f->deformer.get(), BindMarkers(*f->deformer, SpreadMarkers(n)));
  const Eigen::Matrix3Xd neutral = f->solver->MarkerPositions(face.face.NeutralDofs());
  f->map = RbfMap::Fit(neutral, neutral);  // the performer's own face: the identity on the markers
  const Script perf = ExpressionPerformance(face.face, face.presets, {}, 0.5, 0.2);
  const std::vector<int> dof_map = MapScriptDofs(perf, face.face.DofNames());
  for (double t = 0.0; t < perf.Duration(); t += 1.0 / 60.0) {
    f->goals.push_back(f->solver->MarkerPositions(SampleFaceDofs(perf, dof_map, face.face.DofCount(), t)));
  }
  return *f;
}

void BM_ScaleMarkers(benchmark::State& state) {
  SolverFixture& f = Solver(static_cast<int>(state.range(0)));
  Eigen::VectorXd previous = Face().face.NeutralDofs(), dofs;
  size_t frame = 0;
  for (auto _ : state) {
    const Eigen::Matrix3Xd goals = f.map.Evaluate(f.goals[frame]);
    f.solver->Solve(goals, {}, previous, IkOptions{}, &dofs);
    previous = dofs;
    frame = (frame + 1) % f.goals.size();
    benchmark::DoNotOptimize(dofs.data());
  }
}
BENCHMARK(BM_ScaleMarkers)->Arg(13)->Arg(30)->Arg(60)->Arg(120)->Unit(benchmark::kMicrosecond);

void BM_ScaleImage(benchmark::State& state) {
  const int width = static_cast<int>(state.range(0));
  const int height = width == 640 ? 480 : width * 9 / 16;
  SynthOptions o;
  o.rig.width = width;
  o.rig.height = height;
  o.rig.focal_px = 770.0 * width / 640.0;
  o.noise_sigma = 2.0;
  o.keep_bgr = false;
  SyntheticPerformer performer(&Face().face, PerformanceByName(Face(), "happiness"), o);
  SynthFrame frame;
  performer.Render(60, &frame);
  const ColourPredicate predicate = ColourPredicate::DefaultBlue();
  BlobDetector detector(&predicate);
  std::size_t blobs = 0;
  for (auto _ : state) {
    blobs = detector.Detect(frame.stereo.left.image).size() + detector.Detect(frame.stereo.right.image).size();
  }
  state.counters["blobs"] = static_cast<double>(blobs);
  state.counters["pixels"] = 2.0 * width * height;
}
BENCHMARK(BM_ScaleImage)->Arg(640)->Arg(1280)->Arg(1920)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace facecap
