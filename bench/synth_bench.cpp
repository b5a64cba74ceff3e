// Speed of the synthetic performer (src/synth): one 640×480 stereo frame of the default head in
// the paper's rig, σ = 0, head motion on, performing every expression (frames cycle through it):
//   BM_SynthRender           the renderer as shipped (clipped bounding boxes, back-face culling,
//                            incremental edge functions, cached background)
//   BM_SynthRender_Baseline  the reference rasteriser (every triangle, per-pixel barycentrics
//                            from scratch, no culling), otherwise identical
//   BM_SynthRender_Noise     as BM_SynthRender with σ = 2 grey levels of sensor noise
// The time includes deformation, normals, both views, quantisation and YUYV conversion.
// Target: 5–20 ms per stereo frame.
#include <benchmark/benchmark.h>

#include <memory>
#include <string>

#include "muscle/face_io.h"
#include "synth/performer.h"
#include "util/error.h"

namespace facecap {
namespace {

const LoadedFace* DefaultFace(std::string* error) {
  static std::unique_ptr<LoadedFace> face;
  static std::string load_error;
  if (!face && load_error.empty()) {
    try {
      face = std::make_unique<LoadedFace>(LoadFace("default"));
    } catch (const InputError& e) {
      load_error = e.what();
    }
  }
  *error = load_error;
  return face.get();
}

void RunRender(benchmark::State& state, RasterMode mode, double noise) {
  std::string error;
  const LoadedFace* face = DefaultFace(&error);
  if (!face) {
    state.SkipWithError(("cannot load the default face: " + error).c_str());
    return;
  }
  SynthOptions options;
  options.render.mode = mode;
  options.noise_sigma = noise;
  SyntheticPerformer performer(&face->face, PerformanceByName(*face, "all"), options);
  const std::int64_t n = performer.NaturalFrameCount();
  SynthFrame frame;
  std::int64_t f = 0;
  for (auto _ : state) {
    performer.Render(f, &frame);
    benchmark::DoNotOptimize(frame.stereo.left.image.data.data());
    f = (f + 37) % n;
  }
  state.counters["stereo_fps"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["triangles"] = face->face.TriangleCount();
}

void BM_SynthRender(benchmark::State& state) { RunRender(state, RasterMode::kFast, 0.0); }
void BM_SynthRender_Baseline(benchmark::State& state) {
  RunRender(state, RasterMode::kReference, 0.0);
}
void BM_SynthRender_Noise(benchmark::State& state) { RunRender(state, RasterMode::kFast, 2.0); }

BENCHMARK(BM_SynthRender)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SynthRender_Baseline)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SynthRender_Noise)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace facecap
