// The file sources (image folders, videos): pairing, seekable replay, bad files and paths.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "capture/image_folder_source.h"
#include "capture/source_factory.h"
#include "capture/testing/test_frames.h"
#include "capture/video_file_source.h"
#include "util/error.h"

namespace facecap {
namespace {

using namespace std::chrono_literals;
using testing::FreshTempDir;

TEST(FileSources, ImageFoldersPairBySortedName) {
  const auto dir = FreshTempDir("images");
  std::filesystem::create_directories(dir / "left");
  std::filesystem::create_directories(dir / "right");
  for (int k = 0; k < 3; ++k) {
    cv::Mat img(24, 32, CV_8UC3, cv::Scalar(k * 10, 50, 100));
    char name[32];
    std::snprintf(name, sizeof name, "frame_%03d.png", 2 - k);  // written in reverse order
    cv::imwrite((dir / "left" / name).string(), img);
    cv::imwrite((dir / "right" / name).string(), img + cv::Scalar(1, 1, 1));
  }
  auto source =
      OpenStereoSource(SourceSpec::Parse("images:" + (dir / "left").string() + "," + (dir / "right").string()));
  source->Start();
  std::vector<StereoFrame> frames;
  while (auto f = source->Next(10ms)) frames.push_back(std::move(*f));
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[0].left.image.format, PixelFormat::kBgr);
  EXPECT_EQ(frames[0].left.image.row(0)[0], 20);  // frame_000 was the k = 2 image
  EXPECT_EQ(frames[0].right.image.row(0)[0], 21);
  EXPECT_EQ(frames[1].left.timestamp_ns, 33'333'333);
  std::filesystem::remove(dir / "right" / "frame_000.png");
  try {
    ImageFolderSource bad(dir / "left", dir / "right");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("holds 3 images"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ImageFolderSource(dir / "nope", dir / "right"), InputError);
}

TEST(FileSources, VideoFilesPairFrameByFrame) {
  const auto dir = FreshTempDir("videos");
  for (const char* name : {"left.avi", "right.avi"}) {
    cv::VideoWriter w((dir / name).string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25, cv::Size(64, 48));
    ASSERT_TRUE(w.isOpened()) << "this OpenCV cannot write MJPG AVI";
    for (int k = 0; k < 6; ++k) w.write(cv::Mat(48, 64, CV_8UC3, cv::Scalar(k * 30, 0, 0)));
  }
  VideoFileSource source(dir / "left.avi", dir / "right.avi");
  source.Start();
  int n = 0;
  std::int64_t last_t = -1;
  while (auto f = source.Next(10ms)) {
    EXPECT_EQ(f->left.image.width, 64);
    EXPECT_EQ(f->left.image.format, PixelFormat::kBgr);
    EXPECT_GT(f->left.timestamp_ns, last_t);
    last_t = f->left.timestamp_ns;
    ++n;
  }
  EXPECT_EQ(n, 6);
  EXPECT_TRUE(source.AtEnd());
  VideoFileSource missing(dir / "nope.avi", dir / "right.avi");
  EXPECT_THROW(missing.Start(), InputError);
}

// Recordings replay through a seekable source (the GUI's timeline): any pair on request, the
// pairs after it in order, over again after the last; an unreadable image is skipped, naming it.
TEST(FileSources, RecordingsReplaySeekablyFromAnyPair) {
  const auto dir = FreshTempDir("seekable");
  std::filesystem::create_directories(dir / "left");
  std::filesystem::create_directories(dir / "right");
  for (int k = 0; k < 5; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "%03d.png", k);
    cv::imwrite((dir / "left" / name).string(), cv::Mat(24, 32, CV_8UC3, cv::Scalar(k * 10, 50, 100)));
    cv::imwrite((dir / "right" / name).string(), cv::Mat(24, 32, CV_8UC3, cv::Scalar(k * 10 + 1, 50, 100)));
  }
  auto next = [](IndexedStereoSource& s) {
    for (int tries = 0; tries < 100; ++tries) {
      if (auto f = s.Next(100ms)) return *f;
    }
    ADD_FAILURE() << "no frame";
    return StereoFrame{};
  };
  const SourceSpec images = SourceSpec::Parse("images:" + (dir / "left").string() + "," + (dir / "right").string());
  auto source = OpenSeekableRecording(images);
  ASSERT_NE(source, nullptr);
  source->Start();
  EXPECT_EQ(source->length(), 5);
  EXPECT_FALSE(source->Info().live);
  source->Seek(3);
  StereoFrame f = next(*source);
  EXPECT_EQ(source->position(), 3);
  EXPECT_EQ(f.left.image.row(0)[0], 30);
  EXPECT_EQ(f.right.image.row(0)[0], 31);
  EXPECT_EQ(f.left.sequence, 3u);
  f = next(*source);
  EXPECT_EQ(f.left.image.row(0)[0], 40);
  f = next(*source);
  EXPECT_EQ(f.left.image.row(0)[0], 0) << "after the last pair the recording starts over";
  // A damaged image: the pair is skipped and the notice names the file.
  std::ofstream(dir / "left" / "002.png") << "not a png";
  source->Seek(2);
  EXPECT_FALSE(source->Next(100ms).has_value());
  const std::vector<std::string> notices = source->TakeNotices();
  ASSERT_EQ(notices.size(), 1u);
  EXPECT_NE(notices[0].find("002.png"), std::string::npos) << notices[0];
  EXPECT_EQ(next(*source).left.image.row(0)[0], 30) << "the next pair follows";

  // Two videos: a seek repositions both files; decoding then runs on.
  for (const char* name : {"left.avi", "right.avi"}) {
    cv::VideoWriter w((dir / name).string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25, cv::Size(64, 48));
    ASSERT_TRUE(w.isOpened()) << "this OpenCV cannot write MJPG AVI";
    for (int k = 0; k < 6; ++k) w.write(cv::Mat(48, 64, CV_8UC3, cv::Scalar(k * 40, 0, 0)));
  }
  auto videos = OpenSeekableRecording(
      SourceSpec::Parse("videos:" + (dir / "left.avi").string() + "," + (dir / "right.avi").string()));
  ASSERT_NE(videos, nullptr);
  videos->Start();
  EXPECT_EQ(videos->length(), 6);
  EXPECT_NEAR(videos->fps(), 25.0, 1e-9);
  videos->Seek(4);
  EXPECT_NEAR(next(*videos).left.image.row(10)[0], 160, 6);
  videos->Seek(1);
  EXPECT_NEAR(next(*videos).left.image.row(10)[0], 40, 6);
  EXPECT_NEAR(next(*videos).left.image.row(10)[0], 80, 6);
  // Live cameras are not recordings.
  EXPECT_EQ(OpenSeekableRecording(SourceSpec::Parse("v4l2:/dev/video0,/dev/video1")), nullptr);
}

}  // namespace
}  // namespace facecap
