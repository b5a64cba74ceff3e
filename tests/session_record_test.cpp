// Session format: record → replay identity (bytes, timestamps, sequences) across pixel formats
// and sizes, the record header, metadata round trip and index equivalence.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>

#include "capture/session_reader.h"
#include "capture/session_record.h"
#include "capture/session_writer.h"
#include "capture/testing/test_frames.h"
#include "util/error.h"

namespace facecap {
namespace {

using testing::FreshTempDir;
using testing::MakeTestFrame;
using testing::SameFrame;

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

}  // namespace
}  // namespace facecap
