// The paced, seekable stereo sources (synth/synth_source.h): order, looping, seeking, pausing,
// unreadable frames, bad options, and the synthetic performer's frames delivered unchanged.
#include "synth/synth_source.h"

#include <gtest/gtest.h>

#include "test_faces.h"
#include "util/error.h"

namespace facecap {
namespace {

// Frames whose left image's first byte is the frame index; `bad` is unreadable.
IndexedStereoSource::Fetch CountingFetch(std::int64_t bad = -1) {
  return [bad](std::int64_t i, StereoFrame* f) {
    if (i == bad) return false;
    f->left.image = Image(4, 2, PixelFormat::kGrey);
    f->right.image = Image(4, 2, PixelFormat::kGrey);
    f->left.image.data[0] = static_cast<std::uint8_t>(i);
    f->left.timestamp_ns = 1000;
    f->right.timestamp_ns = 1250;  // a skew the source must keep
    return true;
  };
}

IndexedStereoSource::Options Unpaced(bool loop) {
  IndexedStereoSource::Options o;
  o.fps = 30.0;
  o.realtime = false;
  o.loop = loop;
  return o;
}

TEST(SynthSource, DeliversFramesInOrderAndLoops) {
  IndexedStereoSource source(3, CountingFetch(), SourceInfo{}, Unpaced(true));
  source.Start();
  std::int64_t last_ns = 0;
  for (int k = 0; k < 7; ++k) {
    const auto f = source.Next(std::chrono::milliseconds(10));
    ASSERT_TRUE(f);
    EXPECT_EQ(f->left.image.data[0], k % 3);
    EXPECT_EQ(source.position(), k % 3);
    EXPECT_EQ(f->sequence, static_cast<std::uint64_t>(k));  // keeps counting over the loop
    EXPECT_GE(f->left.timestamp_ns, last_ns);               // the steady clock, not the file's
    EXPECT_EQ(f->skew_ns(), 250);
    last_ns = f->left.timestamp_ns;
  }
  EXPECT_FALSE(source.AtEnd());
  EXPECT_EQ(source.Stats().frames, 7u);
  EXPECT_EQ(source.Info().frame_count, 3);
}

TEST(SynthSource, EndsWithoutLoop) {
  IndexedStereoSource source(2, CountingFetch(), SourceInfo{}, Unpaced(false));
  source.Start();
  EXPECT_TRUE(source.Next(std::chrono::milliseconds(1)));
  EXPECT_TRUE(source.Next(std::chrono::milliseconds(1)));
  EXPECT_FALSE(source.Next(std::chrono::milliseconds(1)));
  EXPECT_TRUE(source.AtEnd());
}

TEST(SynthSource, SeekShowsTheFrameEvenWhenPausedAndPauseHoldsIt) {
  IndexedStereoSource source(10, CountingFetch(), SourceInfo{}, Unpaced(true));
  source.Start();
  source.SetPaused(true);
  EXPECT_FALSE(source.Next(std::chrono::milliseconds(1)));
  source.Seek(7);
  const auto f = source.Next(std::chrono::milliseconds(1));
  ASSERT_TRUE(f);
  EXPECT_EQ(f->left.image.data[0], 7);
  EXPECT_FALSE(source.Next(std::chrono::milliseconds(1)));  // still paused
  source.Seek(42);                                          // clamped to the last frame
  const auto g = source.Next(std::chrono::milliseconds(1));
  ASSERT_TRUE(g);
  EXPECT_EQ(g->left.image.data[0], 9);
  source.SetPaused(false);
  const auto h = source.Next(std::chrono::milliseconds(1));
  ASSERT_TRUE(h);
  EXPECT_EQ(h->left.image.data[0], 0);  // after the last frame, looped
}

TEST(SynthSource, PacedDeliveryWaitsForTheFrameTime) {
  IndexedStereoSource::Options o;
  o.fps = 0.5;  // a frame every two seconds: the second is not due within 1 ms
  IndexedStereoSource source(5, CountingFetch(), SourceInfo{}, o);
  source.Start();
  EXPECT_TRUE(source.Next(std::chrono::milliseconds(1)));
  EXPECT_FALSE(source.Next(std::chrono::milliseconds(1)));
  EXPECT_EQ(source.Stats().overrun, 0u);
}

TEST(SynthSource, AnUnreadableFrameIsSkippedWithANotice) {
  SourceInfo info;
  info.description = "test frames";
  IndexedStereoSource source(3, CountingFetch(1), info, Unpaced(false));
  source.Start();
  EXPECT_TRUE(source.Next(std::chrono::milliseconds(1)));
  EXPECT_FALSE(source.Next(std::chrono::milliseconds(1)));
  const auto notices = source.TakeNotices();
  ASSERT_EQ(notices.size(), 1u);
  EXPECT_NE(notices[0].find("frame 1"), std::string::npos) << notices[0];
  EXPECT_NE(notices[0].find("test frames"), std::string::npos) << notices[0];
  EXPECT_EQ(source.Stats().skipped_corrupt, 1u);
  const auto f = source.Next(std::chrono::milliseconds(1));
  ASSERT_TRUE(f);
  EXPECT_EQ(f->left.image.data[0], 2);
}

TEST(SynthSource, BadOptionsAreRefused) {
  IndexedStereoSource::Options o;
  o.fps = 0.0;
  EXPECT_THROW(IndexedStereoSource(3, CountingFetch(), SourceInfo{}, o), InputError);
  EXPECT_THROW(IndexedStereoSource(0, CountingFetch(), SourceInfo{}, Unpaced(true)), InputError);
  EXPECT_THROW(IndexedStereoSource(3, nullptr, SourceInfo{}, Unpaced(true)), InputError);
  EXPECT_THROW(MakeSynthStereoSource(nullptr), InputError);
  ChessboardSourceOptions board;
  board.columns = 1;
  EXPECT_THROW(MakeChessboardSource(board), InputError);
  board = ChessboardSourceOptions{};
  board.square_mm = 0.0;
  EXPECT_THROW(MakeChessboardSource(board), InputError);
}

TEST(SynthSource, ChessboardFramesShowTheBoardInBothViews) {
  ChessboardSourceOptions o;
  o.pacing = Unpaced(false);
  o.poses = 3;
  auto source = MakeChessboardSource(o);
  source->Start();
  for (int i = 0; i < 3; ++i) {
    const auto f = source->Next(std::chrono::milliseconds(1));
    ASSERT_TRUE(f);
    for (const Image* image : {&f->left.image, &f->right.image}) {
      ASSERT_EQ(image->format, PixelFormat::kYuyv);
      // Dark squares and the white board both present: luma spans the board's contrast.
      int dark = 0, bright = 0;
      for (int y = 0; y < image->height; ++y) {
        const std::uint8_t* row = image->row(y);
        for (int x = 0; x < image->width; ++x) {
          const int luma = row[2 * x];
          dark += luma < 50;
          bright += luma > 190;
        }
      }
      EXPECT_GT(dark, 2000) << "pose " << i;
      EXPECT_GT(bright, 2000) << "pose " << i;
    }
  }
  EXPECT_TRUE(source->AtEnd());
}

TEST(SynthSource, TheSyntheticPerformerIsDeliveredFrameForFrame) {
  const LoadedFace face = LoadTestFace("default");
  SynthOptions o;
  o.noise_sigma = 2.0;
  o.keep_bgr = false;
  const Script performance = PerformanceByName(face, "surprise");
  SyntheticPerformer reference(&face.face, performance, o);
  SynthSourceOptions so;
  so.pacing = Unpaced(true);
  so.frames = 4;
  auto source = MakeSynthStereoSource(std::make_unique<SyntheticPerformer>(&face.face, performance, o), so);
  EXPECT_EQ(source->Info().kind, "synthetic");
  EXPECT_EQ(source->Info().width, 640);
  source->Start();
  source->Seek(2);
  SynthFrame expected;
  for (std::int64_t i : {2, 3, 0}) {
    const auto f = source->Next(std::chrono::milliseconds(1));
    ASSERT_TRUE(f);
    reference.Render(i, &expected);
    EXPECT_EQ(f->left.image.data, expected.stereo.left.image.data) << "frame " << i;
    EXPECT_EQ(f->right.image.data, expected.stereo.right.image.data) << "frame " << i;
    EXPECT_EQ(f->left.image.format, PixelFormat::kYuyv);
  }
}

}  // namespace
}  // namespace facecap
