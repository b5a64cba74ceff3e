// The soak run: the synthetic performer as a live 60 frames/s source, on its capture thread
// (CaptureWorker, as a camera would be), through the whole pipeline and the forward model on this
// thread, for a long time. It counts what was captured, processed and dropped, and samples the
// frame-to-face latency (from the moment a frame became available to the moment the deformed
// mesh is ready), the processing time and the resident memory, per interval and overall, so that
// a slow leak, a growing queue or creeping latency shows up as a trend. `facecap-cli soak` and
// `./facecap.sh soak` run it; the figures go to docs/performance.md.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace facecap {

struct SoakOptions {
  double seconds = 1800.0;       // measured time, after the warm-up
  double warmup_s = 5.0;         // start-up, neutral capture: not counted
  double fps = 60.0;             // the performer's frame rate (wall-clock paced)
  double sample_every_s = 60.0;  // one SoakSample per interval
  std::string face = "default";  // LoadFace spec
  std::string performance = "all";
  double noise_sigma = 2.0;
  std::uint64_t seed = 1;
  void Check() const;  // throws InputError naming the field
};

// One interval of the run (the figures are for that interval alone, memory at its end).
struct SoakSample {
  double t_s = 0.0;  // end of the interval, seconds since the warm-up ended
  std::uint64_t processed = 0;
  std::uint64_t dropped = 0;  // frames the pipeline did not get to (source overrun + queue)
  double latency_ms_p50 = 0.0;
  double latency_ms_p99 = 0.0;
  double tracked_fraction = 0.0;  // markers found in the interval's solved frames
  long rss_kb = 0;
  nlohmann::json ToJson() const;
};

struct SoakReport {
  SoakOptions options;
  double elapsed_s = 0.0;
  std::uint64_t frames_captured = 0;   // delivered by the source to the capture thread
  std::uint64_t frames_processed = 0;  // through the pipeline and the forward model
  std::uint64_t frames_dropped = 0;    // source_overrun + queue_dropped
  std::uint64_t source_overrun = 0;    // the capture thread was late for a frame
  std::uint64_t queue_dropped = 0;     // the pipeline was late: dropped from its queue
  std::uint64_t frames_solved = 0;     // processed frames with DOFs (neutral captured)
  double tracked_fraction = 0.0;       // markers × solved frames found
  std::size_t queue_depth_max = 0;     // frames waiting for the pipeline, at most
  double latency_ms_p50 = 0.0, latency_ms_p99 = 0.0, latency_ms_max = 0.0;
  double process_ms_p50 = 0.0, process_ms_p99 = 0.0;  // pipeline + forward model per frame
  long rss_kb_start = 0, rss_kb_end = 0, rss_kb_max = 0;
  std::vector<std::string> notices;  // capture events other than start/stop
  std::vector<SoakSample> samples;
  nlohmann::json ToJson() const;
};

// Runs the soak; `on_sample` (if set) is called on this thread after each interval. Throws
// InputError for bad options or a face that cannot be loaded; a capture error ends the run early
// and is reported in `notices` (with what was measured until then).
SoakReport RunSoak(const SoakOptions& options, const std::function<void(const SoakSample&)>& on_sample = {});

}  // namespace facecap
