// Session format: record → replay identity (bytes, timestamps, sequences) across pixel formats
// and sizes, metadata round trip, index equivalence, and the session and file sources.
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "capture/crc32c.h"
#include "capture/image_folder_source.h"
#include "capture/session_reader.h"
#include "capture/session_record.h"
#include "capture/session_source.h"
#include "capture/session_writer.h"
#include "capture/source_factory.h"
#include "capture/testing/test_frames.h"
#include "capture/video_file_source.h"
#include "util/error.h"

namespace facecap {
namespace {

using namespace std::chrono_literals;
using testing::FreshTempDir;
using testing::MakeTestFrame;
using testing::SameFrame;

TEST(Crc32c, KnownValues) {
  EXPECT_EQ(Crc32c("123456789", 9), 0xE3069283U);  // the standard check value
  EXPECT_EQ(Crc32c("", 0), 0U);
  const std::string s = "The quick brown fox jumps over the lazy dog";
  EXPECT_EQ(Crc32c(s.data(), s.size()), 0x22620404U);
  EXPECT_EQ(Crc32c(s.data() + 10, s.size() - 10, Crc32c(s.data(), 10)), 0x22620404U);
}

TEST(Crc32c, HardwareAndPortablePathsAgree) {
  std::vector<std::uint8_t> data(4099);
  std::uint32_t x = 12345;
  for (auto& b : data) b = static_cast<std::uint8_t>((x = x * 1103515245U + 12345U) >> 24);
  for (std::size_t offset : {0, 1, 3, 7}) {
    for (std::size_t size : {0, 1, 7, 8, 9, 63, 64, 4000}) {
      EXPECT_EQ(Crc32c(data.data() + offset, size), Crc32cPortable(data.data() + offset, size))
          << offset << " " << size;
    }
  }
}

TEST(SessionRecord, HeaderRoundTripAndDamageDetection) {
  const StereoFrame f = MakeTestFrame(7, PixelFormat::kBgr, 30, 20);
  const auto h = SessionRecord::HeaderFor(f);
  std::uint8_t bytes[SessionRecord::kHeaderBytes];
  SessionRecord::Encode(h, bytes);
  const auto back = SessionRecord::Decode(bytes);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->sequence, 7u);
  EXPECT_EQ(back->cameras[1].timestamp_ns, f.right.timestamp_ns);
  EXPECT_EQ(back->cameras[0].format, PixelFormat::kBgr);
  EXPECT_EQ(back->RecordBytes(), 96u + 2u * 30 * 20 * 3);
  for (std::size_t i = 0; i < sizeof bytes; ++i) {
    std::uint8_t damaged[SessionRecord::kHeaderBytes];
    std::memcpy(damaged, bytes, sizeof bytes);
    damaged[i] ^= 0x10;
    EXPECT_FALSE(SessionRecord::Decode(damaged)) << "flip at byte " << i;
  }
}

class SessionRoundTrip : public ::testing::TestWithParam<PixelFormat> {};

TEST_P(SessionRoundTrip, ReplayIsBitIdentical) {
  const PixelFormat format = GetParam();
  const auto dir = FreshTempDir(std::string("roundtrip_") + std::string(PixelFormatName(format))) / "s";
  SessionMetadata meta;
  meta.width = 64;
  meta.height = 48;
  meta.pixel_format = format;
  meta.fps = 30;
  meta.calibration = "rig.json";
  meta.marker_template = "markers13.json";
  meta.source = "test frames";
  meta.cameras = {{"left", "/dev/video0"}, {"right", "/dev/video2"}};
  std::vector<StereoFrame> written;
  {
    SessionWriter writer(dir, meta);
    for (std::uint64_t k = 0; k < 25; ++k) {
      written.push_back(MakeTestFrame(k, format, 64, 48, 3));
      writer.Append(written.back());
    }
    const auto summary = writer.Close();
    EXPECT_EQ(summary.frames, 25u);
    EXPECT_FALSE(summary.failed);
  }
  SessionReader reader(dir);
  EXPECT_TRUE(reader.report().problems.empty()) << reader.report().problems.front();
  EXPECT_EQ(reader.report().from_index, 25u);
  EXPECT_TRUE(reader.report().complete);
  const SessionMetadata& m = reader.metadata();
  EXPECT_EQ(m.pixel_format, format);
  EXPECT_EQ(m.calibration, "rig.json");
  EXPECT_EQ(m.marker_template, "markers13.json");
  EXPECT_EQ(m.cameras[1].device, "/dev/video2");
  EXPECT_EQ(m.frame_count, 25u);
  EXPECT_EQ(m.software_version, FACECAP_VERSION);
  ASSERT_EQ(reader.size(), 25u);
  for (std::size_t i = 0; i < reader.size(); ++i) {
    std::string why;
    const auto f = reader.Read(i);
    ASSERT_TRUE(f);
    EXPECT_TRUE(SameFrame(*f, written[i], &why)) << "frame " << i << ": " << why;
    EXPECT_EQ(reader.frames()[i].timestamp_ns, written[i].timestamp_ns());
  }
  EXPECT_TRUE(reader.Verify().empty());
}

INSTANTIATE_TEST_SUITE_P(Formats, SessionRoundTrip,
                         ::testing::Values(PixelFormat::kYuyv, PixelFormat::kUyvy, PixelFormat::kBgr,
                                           PixelFormat::kGrey),
                         [](const auto& info) { return std::string(PixelFormatName(info.param)); });

TEST(Session, MixedSizesAndPaddedStridesRoundTrip) {
  const auto dir = FreshTempDir("mixed") / "s";
  StereoFrame a = MakeTestFrame(0, PixelFormat::kYuyv, 640, 480);
  StereoFrame b = MakeTestFrame(1, PixelFormat::kGrey, 33, 17);
  b.right.image.stride = 40;  // padded rows
  b.right.image.data.resize(40 * 17, 0xAB);
  {
    SessionWriter writer(dir, SessionMetadata{});
    writer.Append(a);
    writer.Append(b);
  }  // destructor closes
  SessionReader reader(dir);
  ASSERT_EQ(reader.size(), 2u);
  std::string why;
  EXPECT_TRUE(SameFrame(*reader.Read(0), a, &why)) << why;
  EXPECT_TRUE(SameFrame(*reader.Read(1), b, &why)) << why;
}

TEST(Session, RefusesToOverwriteAndRejectsBadFrames) {
  const auto dir = FreshTempDir("overwrite") / "s";
  { SessionWriter writer(dir, SessionMetadata{}); }
  EXPECT_THROW(SessionWriter(dir, SessionMetadata{}), InputError);
  const auto dir2 = FreshTempDir("badframe") / "s";
  SessionWriter writer(dir2, SessionMetadata{});
  StereoFrame empty;
  EXPECT_THROW(writer.Append(empty), InputError);
  EXPECT_THROW(SessionWriter(FreshTempDir("badopt") / "s", SessionMetadata{}, SessionWriter::Options{2.0}),
               InputError);  // would lose more than a second
}

TEST(Session, MetadataErrorsNameFileAndField) {
  const auto dir = FreshTempDir("badmeta");
  try {
    SessionReader reader(dir);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("session.json"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "session.json")
      << R"({"format": "facecap.session", "version": 1, "cameras": [{"name": "l"}, {"name": "r"}],
            "image": {"width": 640, "height": 480, "pixel_format": "RGBA"}, "fps": 30})";
  try {
    ReadSessionMetadata(dir);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("image.pixel_format"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "session.json") << R"({"format": "facecap.session", "version": 9})";
  EXPECT_THROW(ReadSessionMetadata(dir), InputError);
}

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

// One place says what a recording is: the CLI's record (from the first frame) and the GUI's
// (from the source) write the same metadata for the same source.
TEST(Session, MetadataForARecordingDescribesItsSource) {
  SourceInfo info;
  info.description = "videos a.avi + b.avi";
  info.cameras = {"a.avi", "b.avi"};
  info.width = 0;  // not known before the first frame
  info.format = PixelFormat::kBgr;
  const Image first(320, 240, PixelFormat::kBgr);
  SessionMetadata m = MetadataForRecording(info, &first, 25.0, true);
  EXPECT_EQ(m.source, info.description);
  EXPECT_EQ(m.cameras[1].device, "b.avi");
  EXPECT_EQ(m.width, 320);
  EXPECT_EQ(m.height, 240);
  EXPECT_EQ(m.pixel_format, PixelFormat::kBgr);
  EXPECT_DOUBLE_EQ(m.fps, 25.0) << "the source gives no rate";
  EXPECT_EQ(m.calibration, "calib.yml");
  info.fps = 60.0;
  info.width = 640;
  info.height = 480;
  m = MetadataForRecording(info, nullptr, 25.0, false);
  EXPECT_EQ(m.width, 640);
  EXPECT_DOUBLE_EQ(m.fps, 60.0);
  EXPECT_TRUE(m.calibration.empty());
}

TEST(SourceSpec, ParsesAndRejectsWithTheAcceptedForms) {
  EXPECT_EQ(SourceSpec::Parse("v4l2:/dev/video0,/dev/video2").right, "/dev/video2");
  EXPECT_EQ(SourceSpec::Parse("dc1394").kind, SourceSpec::Kind::kDc1394);
  EXPECT_EQ(SourceSpec::Parse("dc1394:0x1,0x2").left, "0x1");
  EXPECT_EQ(SourceSpec::Parse("session:/a/b,c").left, "/a/b,c");
  try {
    SourceSpec::Parse("webcam:0");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("v4l2:DEV,DEV"), std::string::npos);
  }
  EXPECT_THROW(SourceSpec::Parse("v4l2:/dev/video0"), InputError);
  EXPECT_THROW(SourceSpec::Parse("dc1394:zz,0x2"), InputError);
}

}  // namespace
}  // namespace facecap
