// The soak run, briefly: its counters must add up (every captured frame is processed, dropped or
// still queued; the intervals sum to the totals), latency and memory are sampled, and a running
// synthetic performer gets solved. Speed is not tested (the figures of a real soak go to
// docs/performance.md); only that the bookkeeping is right whatever the machine's speed.
#include <gtest/gtest.h>

#include <numeric>

#include "pipeline/soak.h"
#include "util/error.h"

namespace facecap {
namespace {

TEST(Soak, CountersAddUpAndTheFaceIsSolved) {
  // 15 frames/s and a 5-s warm-up: the neutral (a second of frames) is captured even by the
  // ASan+UBSan Debug build, which renders the performer an order of magnitude slower.
  SoakOptions o;
  o.seconds = 6.0;
  o.warmup_s = 5.0;
  o.fps = 15.0;
  o.sample_every_s = 2.0;
  int callbacks = 0;
  const SoakReport r = RunSoak(o, [&callbacks](const SoakSample&) { ++callbacks; });
  EXPECT_TRUE(r.notices.empty()) << r.notices.front();
  EXPECT_GE(r.elapsed_s, 5.9);
  ASSERT_GT(r.frames_processed, 0u);
  EXPECT_GT(r.frames_captured, 0u);
  // The capture thread's frames were either processed, dropped from the queue, or (at most the
  // queue's 2 plus the one in hand at each end) outside the measured time.
  const auto accounted = static_cast<std::int64_t>(r.frames_processed + r.queue_dropped);
  EXPECT_LE(std::abs(accounted - static_cast<std::int64_t>(r.frames_captured)), 3);
  EXPECT_EQ(r.frames_dropped, r.source_overrun + r.queue_dropped);
  EXPECT_LE(r.queue_depth_max, 3u);
  // No more frames than the pacing allows. The source counts the frames it fell behind by when
  // it next renders, so frames that fell due while the frame in hand at the start was being
  // rendered count too: one or two more at 15 frames/s when a render takes ~100 ms (ASan).
  EXPECT_LE(static_cast<double>(r.frames_captured + r.source_overrun), o.fps * r.elapsed_s + 4.0);

  ASSERT_GE(r.samples.size(), 3u);
  EXPECT_EQ(static_cast<int>(r.samples.size()), callbacks);
  std::uint64_t processed = 0, dropped = 0;
  for (const SoakSample& s : r.samples) {
    processed += s.processed;
    dropped += s.dropped;
    EXPECT_GT(s.rss_kb, 0);
  }
  EXPECT_EQ(processed, r.frames_processed);
  EXPECT_EQ(dropped, r.frames_dropped);

  EXPECT_GT(r.latency_ms_p50, 0.0);
  EXPECT_LE(r.latency_ms_p50, r.latency_ms_p99);
  EXPECT_LE(r.latency_ms_p99, r.latency_ms_max + 0.1);
  EXPECT_GT(r.process_ms_p50, 0.0);
  EXPECT_GT(r.rss_kb_start, 0);
  EXPECT_GE(r.rss_kb_max, r.rss_kb_end);

  // Where the machine delivered the neutral's second of frames (Release: in the warm-up; the
  // performer holds its neutral face until then), frames were solved with the markers found. The
  // ASan+UBSan Debug build processes a frame a second or slower, too few for the neutral here.
  if (r.frames_processed >= static_cast<std::uint64_t>(3.0 * o.fps)) {
    ASSERT_GT(r.frames_solved, 0u);
    EXPECT_GT(r.tracked_fraction, 0.9);
  }
  EXPECT_LE(r.frames_solved, r.frames_processed);

  const nlohmann::json j = r.ToJson();
  for (const char* key : {"frames_processed", "frames_dropped", "latency_ms_p50", "latency_ms_p99", "rss_kb_start",
                          "rss_kb_end", "rss_growth_kb", "samples"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["samples"].size(), r.samples.size());
}

TEST(Soak, BadOptionsAreRefusedByName) {
  SoakOptions o;
  o.fps = 0.0;
  EXPECT_THROW(RunSoak(o), InputError);
  o = SoakOptions{};
  o.seconds = -1.0;
  try {
    RunSoak(o);
    FAIL() << "negative seconds accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("seconds"), std::string::npos) << e.what();
  }
  o = SoakOptions{};
  o.face = "/no/such/face.json";
  EXPECT_THROW(RunSoak(o), InputError);
}

}  // namespace
}  // namespace facecap
