// Speed of the synthetic performer (src/synth): one 640×480 stereo frame of the default head in
// the paper's rig, σ = 0, head motion on, performing every expression (frames cycle through it):
//   BM_SynthRender           the renderer as shipped (clipped bounding boxes, back-face culling,
//                            incremental edge functions, cached background)
//   BM_SynthRender_Baseline  the reference rasteriser (every triangle, per-pixel barycentrics
//                            from scratch, no culling), otherwise identical
//   BM_SynthRender_Noise     as BM_SynthRender with σ = 2 grey levels of sensor noise
//   BM_SynthLive             the live demo's camera: σ = 2, the wall's noise cycled over 16
//                            frames and fresh noise only where the face, stickers and hand are
//   BM_SynthLive_Baseline    the same frames with fresh noise on every pixel (= _Noise without
//                            the BGR images)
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

void RunRender(benchmark::State& state, RasterMode mode, double noise, int background_noise_frames = 0,
               bool keep_bgr = true) {
  std::string error;
  const LoadedFace* face = DefaultFace(&error);
  if (!face) {
    state.SkipWithError(("cannot load the default face: " + error).c_str());
    return;
  }
  SynthOptions options;
  options.render.mode = mode;
  options.noise_sigma = noise;
  options.background_noise_frames = background_noise_frames;
  options.keep_bgr = keep_bgr;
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
void BM_SynthRender_Baseline(benchmark::State& state) { RunRender(state, RasterMode::kReference, 0.0); }
void BM_SynthRender_Noise(benchmark::State& state) { RunRender(state, RasterMode::kFast, 2.0); }
void BM_SynthLive(benchmark::State& state) { RunRender(state, RasterMode::kFast, 2.0, 16, false); }
void BM_SynthLive_Baseline(benchmark::State& state) { RunRender(state, RasterMode::kFast, 2.0, 0, false); }

BENCHMARK(BM_SynthRender)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SynthRender_Baseline)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SynthRender_Noise)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SynthLive)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SynthLive_Baseline)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace facecap
