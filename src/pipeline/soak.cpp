#include "pipeline/soak.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <optional>

#include "capture/camera_stream.h"
#include "capture/capture_worker.h"
#include "muscle/face_io.h"
#include "pipeline/pipeline.h"
#include "synth/performer.h"
#include "synth/stereo_rig.h"
#include "synth/synth_source.h"
#include "tracking/colour_predicate.h"
#include "util/error.h"
#include "util/latency_histogram.h"
#include "util/process_stats.h"

namespace facecap {

void SoakOptions::Check() const {
  if (!(seconds > 0.0 && seconds <= 7.0 * 24 * 3600)) throw InputError("soak: seconds must be in (0, 1 week]");
  if (!(warmup_s >= 0.0 && warmup_s <= 600.0)) throw InputError("soak: warm-up must be in [0, 600] s");
  if (!(fps > 0.0 && fps <= 1000.0)) throw InputError("soak: fps must be in (0, 1000]");
  if (!(sample_every_s > 0.0) || !std::isfinite(sample_every_s)) {
    throw InputError("soak: the sample interval must be > 0 s");
  }
  if (!(noise_sigma >= 0.0 && noise_sigma <= 100.0)) throw InputError("soak: noise must be in [0, 100] grey levels");
}

nlohmann::json SoakSample::ToJson() const {
  return {{"t_s", t_s},
          {"processed", processed},
          {"dropped", dropped},
          {"latency_ms_p50", latency_ms_p50},
          {"latency_ms_p99", latency_ms_p99},
          {"tracked_fraction", tracked_fraction},
          {"rss_kb", rss_kb}};
}

nlohmann::json SoakReport::ToJson() const {
  nlohmann::json samples_json = nlohmann::json::array();
  for (const SoakSample& s : samples) samples_json.push_back(s.ToJson());
  return {{"seconds", options.seconds},
          {"warmup_s", options.warmup_s},
          {"fps", options.fps},
          {"face", options.face},
          {"performance", options.performance},
          {"noise", options.noise_sigma},
          {"seed", options.seed},
          {"elapsed_s", elapsed_s},
          {"frames_captured", frames_captured},
          {"frames_processed", frames_processed},
          {"frames_dropped", frames_dropped},
          {"source_overrun", source_overrun},
          {"queue_dropped", queue_dropped},
          {"frames_solved", frames_solved},
          {"tracked_fraction", tracked_fraction},
          {"queue_depth_max", queue_depth_max},
          {"latency_ms_p50", latency_ms_p50},
          {"latency_ms_p99", latency_ms_p99},
          {"latency_ms_max", latency_ms_max},
          {"process_ms_p50", process_ms_p50},
          {"process_ms_p99", process_ms_p99},
          {"rss_kb_start", rss_kb_start},
          {"rss_kb_end", rss_kb_end},
          {"rss_kb_max", rss_kb_max},
          {"rss_growth_kb", rss_kb_end - rss_kb_start},
          {"notices", notices},
          {"samples", samples_json}};
}

SoakReport RunSoak(const SoakOptions& options, const std::function<void(const SoakSample&)>& on_sample) {
  options.Check();
  SoakReport report;
  report.options = options;
  const LoadedFace face = LoadFace(options.face);

  SynthOptions so;
  so.fps = options.fps;
  so.noise_sigma = options.noise_sigma;
  so.seed = options.seed;
  so.keep_bgr = false;
  so.background_noise_frames = 16;  // as the GUI's live demo
  auto performer = std::make_unique<SyntheticPerformer>(&face.face, PerformanceByName(face, options.performance), so);
  const StereoRig rig = CalibrationOf(performer->rig());
  SynthSourceOptions source_options;
  source_options.pacing.loop = true;
  source_options.pacing.realtime = true;
  std::unique_ptr<IndexedStereoSource> source = MakeSynthStereoSource(std::move(performer), source_options);
  IndexedStereoSource* seekable = source.get();  // owned by the worker; Seek() is thread-safe

  PipelineOptions po;
  po.fps = options.fps;
  Pipeline pipeline(&face, rig, ColourPredicate::DefaultBlue(), TemplateForFace(face.face), po);
  Eigen::Matrix3Xd positions;

  CaptureWorker::Options wo;
  wo.queue_capacity = 2;  // the freshest frames: an older one is dropped, never processed late
  CaptureWorker worker(std::move(source), wo);
  worker.Start();

  using Clock = std::chrono::steady_clock;
  const Clock::time_point start = Clock::now();
  const auto warmup = std::chrono::duration<double>(options.warmup_s);
  const auto total = warmup + std::chrono::duration<double>(options.seconds);
  bool measuring = options.warmup_s == 0.0;
  Clock::time_point measure_start = start;
  if (measuring) report.rss_kb_start = ResidentSetKb();
  LatencyHistogram latency, process, interval_latency;
  CaptureWorker::Stats base{};  // the worker's counters when measuring began
  SoakSample last{};            // counters at the previous sample
  double next_sample_s = options.sample_every_s;
  std::uint64_t solved_markers = 0, solved_found = 0, interval_markers = 0, interval_found = 0;

  auto drop_count = [](const CaptureWorker::Stats& s) { return s.source.overrun + s.queue_dropped; };
  auto take_sample = [&](double t_s) {
    const CaptureWorker::Stats s = worker.stats();
    SoakSample sample;
    sample.t_s = t_s;
    sample.processed = report.frames_processed - last.processed;
    sample.dropped = (drop_count(s) - drop_count(base)) - last.dropped;
    sample.latency_ms_p50 = interval_latency.Percentile(0.5);
    sample.latency_ms_p99 = interval_latency.Percentile(0.99);
    sample.tracked_fraction =
        interval_markers ? static_cast<double>(interval_found) / static_cast<double>(interval_markers) : 0.0;
    interval_markers = interval_found = 0;
    sample.rss_kb = ResidentSetKb();
    report.rss_kb_max = std::max(report.rss_kb_max, sample.rss_kb);
    last.processed += sample.processed;
    last.dropped += sample.dropped;
    interval_latency.Clear();
    report.samples.push_back(sample);
    if (on_sample) on_sample(sample);
  };

  while (Clock::now() - start < total) {
    std::optional<StereoFrame> frame = worker.frames().Pop(std::chrono::milliseconds(100));
    if (!measuring && Clock::now() - start >= warmup) {
      measuring = true;
      measure_start = Clock::now();
      base = worker.stats();
      report.rss_kb_start = ResidentSetKb();
      report.rss_kb_max = report.rss_kb_start;
    }
    if (!frame) {
      if (!worker.running()) break;  // the capture thread ended: an error, reported below
      continue;
    }
    if (measuring) report.queue_depth_max = std::max(report.queue_depth_max, worker.frames().size() + 1);
    const std::int64_t available_ns = frame->left.timestamp_ns;
    const Clock::time_point t0 = Clock::now();
    const FrameRecord record = pipeline.Process(*frame);
    if (record.dofs.size() == face.face.DofCount()) pipeline.deformer().Deform(record.dofs, &positions);
    const std::int64_t done_ns = MonotonicNowNs();
    // The performer holds its neutral face until the neutral reference is captured (as the GUI's
    // demo does): a loaded machine may drop too many frames of the first second.
    if (!record.neutral_ready && static_cast<double>(seekable->position()) > 0.8 * options.fps) seekable->Seek(0);
    if (!measuring) continue;
    const double ms = static_cast<double>(done_ns - available_ns) / 1e6;
    latency.Add(ms);
    interval_latency.Add(ms);
    process.Add(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    ++report.frames_processed;
    if (record.neutral_ready) {
      ++report.frames_solved;
      const auto found = static_cast<std::uint64_t>(std::count(record.lost.begin(), record.lost.end(), false));
      solved_markers += record.lost.size();
      solved_found += found;
      interval_markers += record.lost.size();
      interval_found += found;
    }
    const double t_s = std::chrono::duration<double>(Clock::now() - measure_start).count();
    if (t_s >= next_sample_s) {
      take_sample(t_s);
      next_sample_s += options.sample_every_s;
    }
  }
  worker.Stop();
  const double elapsed = measuring ? std::chrono::duration<double>(Clock::now() - measure_start).count() : 0.0;
  // The last, partial interval, if anything happened in it.
  if (measuring && (report.samples.empty() || report.frames_processed > last.processed ||
                    drop_count(worker.stats()) - drop_count(base) > last.dropped)) {
    take_sample(elapsed);
  }

  const CaptureWorker::Stats s = worker.stats();
  report.elapsed_s = elapsed;
  report.frames_captured = s.captured - base.captured;
  report.source_overrun = s.source.overrun - base.source.overrun;
  report.queue_dropped = s.queue_dropped - base.queue_dropped;
  report.frames_dropped = report.source_overrun + report.queue_dropped;
  report.tracked_fraction =
      solved_markers ? static_cast<double>(solved_found) / static_cast<double>(solved_markers) : 0.0;
  report.latency_ms_p50 = latency.Percentile(0.5);
  report.latency_ms_p99 = latency.Percentile(0.99);
  report.latency_ms_max = latency.max_ms();
  report.process_ms_p50 = process.Percentile(0.5);
  report.process_ms_p99 = process.Percentile(0.99);
  report.rss_kb_end = ResidentSetKb();
  report.rss_kb_max = std::max(report.rss_kb_max, report.rss_kb_end);
  for (const CaptureEvent& e : worker.TakeEvents()) {
    if (e.type == CaptureEvent::Type::kStarted || e.type == CaptureEvent::Type::kStopped) continue;
    report.notices.push_back(std::string(CaptureEventTypeName(e.type)) + ": " + e.message);
  }
  return report;
}

}  // namespace facecap
