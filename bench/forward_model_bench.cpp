// Speed of the forward model (method.md §4) on the project's faces, all DOFs active (random within
// bounds, jaw open):
//   BM_ForwardModel/FACE           FaceDeformer::Deform (candidate sets, hoisted constants)
//   BM_ForwardModel_Baseline/FACE  DeformNaive (every vertex against every muscle)
//   BM_ForwardModelNormals/FACE    Deform + ComputeVertexNormals (what a frame of the GUI costs)
// Targets: ≤ 30 µs for GeoFace, ≤ 0.3 ms for the default head (Deform alone). "default-x4" is the
// default head subdivided once (SubdivideFace: ~4× the vertices), for the scaling table.
//
// GeoFace is read from FACECAP_GEOFACE_DIR or the asset's default folder; a face that does not
// load is reported as an error of its benchmarks, not a crash.
#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <random>
#include <string>

#include "muscle/deformer.h"
#include "muscle/face_io.h"
#include "util/error.h"

namespace facecap {
namespace {

struct BenchFace {
  std::unique_ptr<LoadedFace> loaded;
  std::unique_ptr<FaceDeformer> deformer;
  Eigen::VectorXd dofs;
  std::string error;
};

// Loaded on first use, once per program.
const BenchFace& GetFace(const std::string& name) {
  static std::map<std::string, BenchFace> cache;
  auto it = cache.find(name);
  if (it != cache.end()) return it->second;
  BenchFace& f = cache[name];
  try {
    // "NAME-x4": the face subdivided once (each triangle into four), the vertex-count axis.
    const bool subdivided = name.size() > 3 && name.ends_with("-x4");
    f.loaded = std::make_unique<LoadedFace>(LoadFace(subdivided ? name.substr(0, name.size() - 3) : name));
    if (subdivided) f.loaded->face = SubdivideFace(f.loaded->face, 1);
    const FaceModel& face = f.loaded->face;
    f.deformer = std::make_unique<FaceDeformer>(&face);
    std::mt19937 rng(12345);
    const std::vector<Dof> dofs = face.Dofs();
    f.dofs.resize(static_cast<Eigen::Index>(dofs.size()));
    for (size_t i = 0; i < dofs.size(); ++i) {
      double lo = dofs[i].min;
      if (dofs[i].type == DofType::kJaw) lo = 0.5 * dofs[i].max;  // jaw open
      // Contractions strictly inside (0, max] so that no muscle is skipped as inactive.
      if (dofs[i].type == DofType::kLinear || dofs[i].type == DofType::kEllipsoid) {
        lo = dofs[i].min + 0.1 * (dofs[i].max - dofs[i].min);
      }
      f.dofs[static_cast<Eigen::Index>(i)] = std::uniform_real_distribution<double>(lo, dofs[i].max)(rng);
    }
  } catch (const InputError& e) {
    f.error = "cannot load face '" + name + "': " + e.what();
  }
  return f;
}

void SetCounters(benchmark::State& state, const FaceModel& face) {
  state.counters["vertices"] = face.VertexCount();
  state.counters["dofs"] = face.DofCount();
  state.SetItemsProcessed(state.iterations() * face.VertexCount());
}

void ForwardModel(benchmark::State& state, const std::string& name) {
  const BenchFace& f = GetFace(name);
  if (!f.loaded) {
    state.SkipWithError(f.error.c_str());
    return;
  }
  Eigen::Matrix3Xd positions;
  for (auto _ : state) {
    f.deformer->Deform(f.dofs, &positions);
    benchmark::DoNotOptimize(positions.data());
    benchmark::ClobberMemory();
  }
  SetCounters(state, f.loaded->face);
}

void ForwardModelBaseline(benchmark::State& state, const std::string& name) {
  const BenchFace& f = GetFace(name);
  if (!f.loaded) {
    state.SkipWithError(f.error.c_str());
    return;
  }
  Eigen::Matrix3Xd positions;
  for (auto _ : state) {
    DeformNaive(f.loaded->face, f.dofs, &positions);
    benchmark::DoNotOptimize(positions.data());
    benchmark::ClobberMemory();
  }
  SetCounters(state, f.loaded->face);
}

void ForwardModelNormals(benchmark::State& state, const std::string& name) {
  const BenchFace& f = GetFace(name);
  if (!f.loaded) {
    state.SkipWithError(f.error.c_str());
    return;
  }
  Eigen::Matrix3Xd positions, normals;
  for (auto _ : state) {
    f.deformer->Deform(f.dofs, &positions);
    ComputeVertexNormals(positions, f.loaded->face.triangles, &normals);
    benchmark::DoNotOptimize(normals.data());
    benchmark::ClobberMemory();
  }
  SetCounters(state, f.loaded->face);
}

const bool kRegistered = [] {
  for (const std::string face : {"geoface", "default", "default-x4"}) {
    benchmark::RegisterBenchmark(("BM_ForwardModel/" + face).c_str(), ForwardModel, face)
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("BM_ForwardModel_Baseline/" + face).c_str(), ForwardModelBaseline, face)
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("BM_ForwardModelNormals/" + face).c_str(), ForwardModelNormals, face)
        ->Unit(benchmark::kMicrosecond);
  }
  return true;
}();

}  // namespace
}  // namespace facecap
