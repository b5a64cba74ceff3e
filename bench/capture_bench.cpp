// Session replay speed: SessionReader (index check at open, pread, CRC-32 verification of every
// frame) against a baseline that streams frames.bin with a plain std::ifstream and checks
// nothing. Both report frames/s; the difference is the price of integrity checking.
#include <benchmark/benchmark.h>

#include <cstring>
#include <fstream>

#include "capture/crc32c.h"
#include "capture/session_reader.h"
#include "capture/session_record.h"
#include "capture/session_writer.h"
#include "capture/testing/test_frames.h"

namespace facecap {
namespace {

constexpr int kFrames = 60;

// A 60-frame 640x480 YUYV session, recorded once per process.
const std::filesystem::path& BenchSession() {
  static const std::filesystem::path dir = [] {
    const auto d = testing::FreshTempDir("capture_bench") / "session";
    SessionWriter writer(d, SessionMetadata{});
    for (int k = 0; k < kFrames; ++k) {
      writer.Append(testing::MakeTestFrame(static_cast<std::uint64_t>(k), PixelFormat::kYuyv, 640, 480));
    }
    writer.Close();
    return d;
  }();
  return dir;
}

void BM_SessionReplay(benchmark::State& state) {
  SessionReader reader(BenchSession());
  StereoFrame frame;
  std::int64_t frames = 0;
  for (auto _ : state) {
    for (std::size_t i = 0; i < reader.size(); ++i) {
      if (!reader.ReadInto(i, frame)) state.SkipWithError("damaged frame");
      benchmark::DoNotOptimize(frame.left.image.data.data());
      ++frames;
    }
  }
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
  state.SetBytesProcessed(frames * 2 * 640 * 480 * 2);
}
BENCHMARK(BM_SessionReplay)->Unit(benchmark::kMillisecond);

void BM_SessionReplay_Baseline(benchmark::State& state) {
  const auto path = BenchSession() / SessionFiles::kFrames;
  std::vector<std::uint8_t> left, right;
  std::int64_t frames = 0;
  for (auto _ : state) {
    std::ifstream in(path, std::ios::binary);
    in.seekg(SessionRecord::kFileHeaderBytes);
    std::uint8_t head[SessionRecord::kHeaderBytes];
    while (in.read(reinterpret_cast<char*>(head), sizeof head)) {
      // The two image sizes (little-endian u32 at the end of each camera block), nothing else.
      std::uint32_t lb, rb;
      std::memcpy(&lb, head + 16 + 32, 4);
      std::memcpy(&rb, head + 16 + 36 + 32, 4);
      left.resize(lb);
      right.resize(rb);
      in.read(reinterpret_cast<char*>(left.data()), lb);
      in.read(reinterpret_cast<char*>(right.data()), rb);
      benchmark::DoNotOptimize(left.data());
      ++frames;
    }
  }
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
  state.SetBytesProcessed(frames * 2 * 640 * 480 * 2);
}
BENCHMARK(BM_SessionReplay_Baseline)->Unit(benchmark::kMillisecond);

void BM_SessionOpen(benchmark::State& state) {
  for (auto _ : state) {
    SessionReader reader(BenchSession());
    benchmark::DoNotOptimize(reader.size());
  }
}
BENCHMARK(BM_SessionOpen)->Unit(benchmark::kMicrosecond);

void BM_Crc32c(benchmark::State& state) {
  std::vector<std::uint8_t> data(static_cast<std::size_t>(state.range(0)), 0x5A);
  for (auto _ : state) benchmark::DoNotOptimize(Crc32c(data.data(), data.size()));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * state.range(0));
}
BENCHMARK(BM_Crc32c)->Arg(640 * 480 * 2);

}  // namespace
}  // namespace facecap
