// `process videos:L,R` of two 640×480 Motion-JPEG videos (the synthetic performer's six
// expressions with head motion, 120 frames at 30 frames/s, written once per process through
// OpenCV's MJPG writer):
//
//   BM_ProcessVideos           ProcessSource over both videos: decoding, tracking (the BGR
//                              frames as YUYV), head frame, filter, RBF, IK, expression, and the
//                              output files; the performer is not fitted (--no-calibrate)
//   BM_ProcessVideos_Baseline  decoding the two videos alone (VideoFileSource)
//
// frames/s is stereo frames per second on one core.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <opencv2/videoio.hpp>

#include "capture/source_factory.h"
#include "pipeline/offline.h"
#include "synth/performer.h"
#include "synth/stereo_rig.h"

namespace facecap {
namespace {

constexpr int kFrames = 120;

struct Videos {
  std::filesystem::path dir;
  std::string spec;
};

const Videos& Data() {
  static const Videos* data = [] {
    auto* v = new Videos;
    v->dir = std::filesystem::temp_directory_path() / "facecap_video_bench";
    std::filesystem::remove_all(v->dir);
    std::filesystem::create_directories(v->dir);
    const LoadedFace face = LoadFace("default");
    SynthOptions o;
    o.noise_sigma = 2.0;
    o.head_motion.enabled = true;
    SyntheticPerformer performer(&face.face, PerformanceByName(face, "all"), o);
    CalibrationOf(performer.rig()).Save(v->dir / "calib.yml");
    cv::VideoWriter left((v->dir / "left.avi").string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30,
                         cv::Size(640, 480));
    cv::VideoWriter right((v->dir / "right.avi").string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30,
                          cv::Size(640, 480));
    SynthFrame f;
    auto mat = [](const Image& bgr) {
      return cv::Mat(bgr.height, bgr.width, CV_8UC3, const_cast<std::uint8_t*>(bgr.data.data()),
                     static_cast<size_t>(bgr.stride));
    };
    for (int k = 0; k < kFrames; ++k) {
      performer.Render(k, &f);
      left.write(mat(f.bgr[0]));
      right.write(mat(f.bgr[1]));
    }
    v->spec = "videos:" + (v->dir / "left.avi").string() + "," + (v->dir / "right.avi").string();
    return v;
  }();
  return *data;
}

void BM_ProcessVideos(benchmark::State& state) {
  const Videos& v = Data();
  ProcessOptions o;
  o.calibrate = false;
  o.calibration = v.dir / "calib.yml";
  std::size_t frames = 0;
  for (auto _ : state) {
    const ProcessSummary s = ProcessSource(v.spec, v.dir / "out", o);
    frames += s.frames;
    benchmark::DoNotOptimize(s.tracked_fraction);
  }
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ProcessVideos)->Unit(benchmark::kMillisecond);

void BM_ProcessVideos_Baseline(benchmark::State& state) {
  const Videos& v = Data();
  std::size_t frames = 0;
  for (auto _ : state) {
    std::unique_ptr<StereoSource> source = OpenStereoSource(SourceSpec::Parse(v.spec));
    source->Start();
    while (!source->AtEnd()) {
      if (auto f = source->Next(std::chrono::milliseconds(1000))) {
        ++frames;
        benchmark::DoNotOptimize(f->left.image.data.data());
      }
    }
  }
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ProcessVideos_Baseline)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace facecap
