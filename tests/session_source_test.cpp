// The session source (capture/session_source.h): a recorded session replayed as a source.
#include <gtest/gtest.h>

#include <chrono>

#include "capture/session_source.h"
#include "capture/session_writer.h"
#include "capture/source_factory.h"
#include "capture/testing/test_frames.h"

namespace facecap {
namespace {

using namespace std::chrono_literals;
using testing::FreshTempDir;
using testing::MakeTestFrame;
using testing::SameFrame;

TEST(SessionSource, ReplaysThroughTheSourceInterface) {
  const auto dir = FreshTempDir("source") / "s";
  {
    SessionWriter writer(dir, SessionMetadata{});
    for (std::uint64_t k = 0; k < 5; ++k) writer.Append(MakeTestFrame(k));
  }
  auto source = OpenStereoSource(SourceSpec::Parse("session:" + dir.string()));
  source->Start();
  EXPECT_EQ(source->Info().frame_count, 5);
  EXPECT_EQ(source->Info().kind, "session");
  int n = 0;
  while (auto f = source->Next(10ms)) {
    std::string why;
    EXPECT_TRUE(SameFrame(*f, MakeTestFrame(static_cast<std::uint64_t>(n)), &why)) << why;
    ++n;
  }
  EXPECT_EQ(n, 5);
  EXPECT_TRUE(source->AtEnd());
}

TEST(SessionSource, RealtimePacingFollowsTimestamps) {
  const auto dir = FreshTempDir("realtime") / "s";
  {
    SessionWriter writer(dir, SessionMetadata{});
    for (std::uint64_t k = 0; k < 4; ++k) writer.Append(MakeTestFrame(k));  // 33 ms apart
  }
  SessionSource::Options o;
  o.realtime = true;
  SessionSource source(dir, o);
  source.Start();
  const auto start = std::chrono::steady_clock::now();
  int n = 0;
  while (n < 4) n += source.Next(1s) ? 1 : 0;
  EXPECT_GE(std::chrono::steady_clock::now() - start, 95ms);  // 3 intervals of 33.3 ms
}

}  // namespace
}  // namespace facecap
