// The IEEE-1394 backend against the fake libdc1394 (real dc1394 structures and error codes),
// and the real library on this machine, which has no 1394 bus: it must fail cleanly.
#include <gtest/gtest.h>

#include "capture/capture_error.h"
#include "capture/dc1394_stereo_source.h"
#include "capture/testing/fake_dc1394.h"

namespace facecap {
namespace {

using namespace std::chrono_literals;

constexpr std::uint64_t kLeftGuid = 0x0814436100000001ULL;
constexpr std::uint64_t kRightGuid = 0x0814436100000002ULL;

FakeDc1394Bus TwoCameras() {
  FakeDc1394Bus bus;
  FakeDc1394Camera a;
  a.guid = kLeftGuid;
  a.rates.push_back(DC1394_FRAMERATE_60);
  FakeDc1394Camera b = a;
  b.guid = kRightGuid;
  b.offset_us = 80;  // same bus: a small constant offset
  bus.cameras = {a, b};
  return bus;
}

Dc1394Options Rate(double fps) {
  Dc1394Options o;
  o.fps = fps;
  return o;
}

CaptureError StartError(StereoSource& source) {
  try {
    source.Start();
  } catch (const CaptureError& e) {
    return e;
  }
  ADD_FAILURE() << "Start() did not throw";
  return CaptureError(CaptureErrorKind::kDriverError, "none");
}

TEST(Dc1394, RealLibraryWithoutBusFailsCleanly) {
  auto source = MakeDc1394StereoSource();  // the real libdc1394
  const CaptureError e = StartError(*source);
  EXPECT_EQ(e.kind(), CaptureErrorKind::kNoDevice);
  EXPECT_NE(std::string(e.what()).find("IEEE-1394"), std::string::npos) << e.what();
  source->Stop();
}

TEST(Dc1394, EnumeratesCamerasWithVendorAndModel) {
  FakeDc1394Ops fake(TwoCameras());
  const auto cams = EnumerateDc1394Cameras(fake);
  ASSERT_EQ(cams.size(), 2u);
  EXPECT_EQ(cams[0].guid, kLeftGuid);
  EXPECT_EQ(cams[0].vendor, "Fake Imaging");
  EXPECT_EQ(cams[1].model, "IIDC-640");
  EXPECT_EQ(fake.contexts_open(), 0);
  EXPECT_EQ(fake.lists_open(), 0);
  EXPECT_EQ(fake.cameras_open(), 0);
}

TEST(Dc1394, NoSubsystemIsNoDevice) {
  FakeDc1394Bus bus = TwoCameras();
  bus.no_subsystem = true;
  FakeDc1394Ops fake(bus);
  EXPECT_THROW(EnumerateDc1394Cameras(fake), CaptureError);
  auto source = MakeDc1394StereoSource({}, {}, fake);
  EXPECT_EQ(StartError(*source).kind(), CaptureErrorKind::kNoDevice);
}

TEST(Dc1394, EnumerationErrorIsReportedWithTheLibraryText) {
  FakeDc1394Bus bus = TwoCameras();
  bus.enumerate_error = DC1394_IOCTL_FAILURE;
  FakeDc1394Ops fake(bus);
  auto source = MakeDc1394StereoSource({}, {}, fake);
  const CaptureError e = StartError(*source);
  EXPECT_EQ(e.kind(), CaptureErrorKind::kNoDevice);
  EXPECT_NE(std::string(e.what()).find(Dc1394ErrorText(DC1394_IOCTL_FAILURE)), std::string::npos) << e.what();
  source.reset();
  EXPECT_EQ(fake.contexts_open(), 0);
}

TEST(Dc1394, OneCameraIsNotARig) {
  FakeDc1394Bus bus = TwoCameras();
  bus.cameras.pop_back();
  FakeDc1394Ops fake(bus);
  auto source = MakeDc1394StereoSource({}, {}, fake);
  const CaptureError e = StartError(*source);
  EXPECT_EQ(e.kind(), CaptureErrorKind::kNoDevice);
  EXPECT_NE(std::string(e.what()).find("found 1 camera"), std::string::npos) << e.what();
  EXPECT_EQ(fake.cameras_open(), 0);  // the left camera was released again
}

TEST(Dc1394, UnknownGuidNamesTheCamerasFound) {
  FakeDc1394Ops fake(TwoCameras());
  Dc1394Options o;
  o.right_guid = 0x1234;
  auto source = MakeDc1394StereoSource(o, {}, fake);
  const CaptureError e = StartError(*source);
  EXPECT_NE(std::string(e.what()).find("0x0000000000001234"), std::string::npos) << e.what();
  EXPECT_NE(std::string(e.what()).find("0x0814436100000002"), std::string::npos) << e.what();
}

TEST(Dc1394, MissingModeOrRateIsUnsupportedFormat) {
  FakeDc1394Bus bus = TwoCameras();
  bus.cameras[1].modes = {DC1394_VIDEO_MODE_640x480_MONO8};
  FakeDc1394Ops fake(bus);
  auto source = MakeDc1394StereoSource({}, {}, fake);
  EXPECT_EQ(StartError(*source).kind(), CaptureErrorKind::kUnsupportedFormat);
  FakeDc1394Ops fake2(TwoCameras());
  auto source2 = MakeDc1394StereoSource(Rate(120), {}, fake2);
  const CaptureError e = StartError(*source2);
  EXPECT_EQ(e.kind(), CaptureErrorKind::kUnsupportedFormat);
  EXPECT_NE(std::string(e.what()).find("120"), std::string::npos);
  EXPECT_THROW(MakeDc1394StereoSource(Rate(25), {}, fake2), InputError);  // not an IIDC rate
}

TEST(Dc1394, NoBandwidthSaysWhatToDo) {
  FakeDc1394Bus bus = TwoCameras();
  bus.cameras[1].setup_error = DC1394_NO_BANDWIDTH;
  FakeDc1394Ops fake(bus);
  auto source = MakeDc1394StereoSource({}, {}, fake);
  const CaptureError e = StartError(*source);
  EXPECT_NE(std::string(e.what()).find("bandwidth"), std::string::npos);
  EXPECT_FALSE(fake.state(kLeftGuid).capturing);
  EXPECT_FALSE(fake.state(kLeftGuid).transmitting);
  EXPECT_EQ(fake.cameras_open(), 0);
}

TEST(Dc1394, ConfiguresModeRateSpeedFeaturesAndCapturesPairs) {
  FakeDc1394Ops fake(TwoCameras());
  Dc1394Options o = Rate(60);
  o.iso_speed_mbps = 800;
  auto source = MakeDc1394StereoSource(o, {}, fake);
  source->Start();
  for (auto guid : {kLeftGuid, kRightGuid}) {
    const auto st = fake.state(guid);
    EXPECT_EQ(st.mode, DC1394_VIDEO_MODE_640x480_YUV422);
    EXPECT_EQ(st.rate, DC1394_FRAMERATE_60);
    EXPECT_EQ(st.speed, DC1394_ISO_SPEED_800);
    EXPECT_EQ(st.operation, DC1394_OPERATION_MODE_1394B);
    EXPECT_EQ(st.features.at(DC1394_FEATURE_EXPOSURE), DC1394_FEATURE_MODE_MANUAL);
    EXPECT_EQ(st.features.at(DC1394_FEATURE_WHITE_BALANCE), DC1394_FEATURE_MODE_MANUAL);
    EXPECT_TRUE(st.transmitting);
  }
  const SourceInfo info = source->Info();
  EXPECT_EQ(info.kind, "dc1394");
  EXPECT_EQ(info.format, PixelFormat::kUyvy);
  EXPECT_EQ(info.cameras[0], "1394:0x0814436100000001");
  std::vector<StereoFrame> pairs;
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (pairs.size() < 10 && std::chrono::steady_clock::now() < deadline) {
    if (auto f = source->Next(100ms)) pairs.push_back(std::move(*f));
  }
  source->Stop();
  ASSERT_EQ(pairs.size(), 10u);
  for (const auto& f : pairs) {
    EXPECT_EQ(f.left.sequence, f.right.sequence);
    EXPECT_EQ(f.skew_ns(), 80'000);  // bus-synchronised: the cameras' real offset, exactly
    EXPECT_EQ(f.left.image.format, PixelFormat::kUyvy);
    const int k = static_cast<int>(f.left.sequence);
    EXPECT_EQ(f.left.image.row(10)[20], FakeDc1394Pattern(k, 20, 10));
    EXPECT_EQ(f.left.timestamp_ns, static_cast<std::int64_t>(fake.TimestampUs(kLeftGuid, k)) * 1000);
  }
  EXPECT_EQ(fake.cameras_open(), 0);
  EXPECT_FALSE(fake.state(kLeftGuid).capturing);
}

TEST(Dc1394, FeaturesThatStayAutomaticAreWarnings) {
  FakeDc1394Bus bus = TwoCameras();
  bus.cameras[0].feature_error = DC1394_FUNCTION_NOT_SUPPORTED;
  FakeDc1394Ops fake(bus);
  auto source = MakeDc1394StereoSource({}, {}, fake);
  source->Start();
  const auto warnings = source->Info().warnings;
  source->Stop();
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_NE(warnings[0].find("exposure"), std::string::npos);
}

TEST(Dc1394, DroppedFramesShowAsSequenceGaps) {
  FakeDc1394Bus bus = TwoCameras();
  bus.cameras[1].dropped_frames = {3, 4};
  FakeDc1394Ops fake(bus);
  auto source = MakeDc1394StereoSource(Rate(60), {}, fake);
  source->Start();
  std::vector<std::uint64_t> seqs;
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (seqs.size() < 8 && std::chrono::steady_clock::now() < deadline) {
    if (auto f = source->Next(100ms)) seqs.push_back(f->right.sequence);
  }
  const SourceStats st = source->Stats();
  source->Stop();
  EXPECT_EQ(seqs, (std::vector<std::uint64_t>{0, 1, 2, 5, 6, 7, 8, 9}));
  EXPECT_EQ(st.dropped_right, 2u);
  EXPECT_EQ(st.unpaired_left, 2u);
}

TEST(Dc1394, CaptureFailureMidStreamIsUnplugged) {
  FakeDc1394Bus bus = TwoCameras();
  bus.cameras[0].fail_after_frames = 5;
  FakeDc1394Ops fake(bus);
  auto source = MakeDc1394StereoSource(Rate(60), {}, fake);
  source->Start();
  bool unplugged = false;
  for (int i = 0; i < 100 && !unplugged; ++i) {
    try {
      source->Next(100ms);
    } catch (const CaptureError& e) {
      unplugged = e.kind() == CaptureErrorKind::kUnplugged;
    }
  }
  source->Stop();
  EXPECT_TRUE(unplugged);
  EXPECT_EQ(fake.cameras_open(), 0);
}

}  // namespace
}  // namespace facecap
