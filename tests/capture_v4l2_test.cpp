// The real V4L2 backend (V4l2Camera, enumeration, the stereo source) against the fake device:
// negotiation, controls, mmap streaming, timestamps and sequences, and every error a driver
// gives — plus one test against the real system for a missing /dev/videoN.
#include <gtest/gtest.h>
#include <linux/videodev2.h>

#include <cerrno>
#include <opencv2/imgcodecs.hpp>

#include "capture/capture_error.h"
#include "capture/testing/fake_v4l2_device.h"
#include "capture/v4l2_camera.h"
#include "capture/v4l2_devices.h"
#include "capture/v4l2_stereo_source.h"

namespace facecap {
namespace {

using namespace std::chrono_literals;

V4l2Camera::Options SmallOptions() {
  V4l2Camera::Options o;
  o.width = 640;
  o.height = 480;
  o.fps = 30;
  return o;
}

CaptureErrorKind StartKind(V4l2Camera& cam, std::string* message = nullptr) {
  try {
    cam.Start();
  } catch (const CaptureError& e) {
    if (message) *message = e.what();
    return e.kind();
  }
  ADD_FAILURE() << "Start() did not throw";
  return CaptureErrorKind::kDriverError;
}

TEST(V4l2Camera, MissingRealDeviceFailsWithAClearMessage) {
  V4l2Camera cam("/dev/video97", SmallOptions());  // the real syscalls
  std::string message;
  EXPECT_EQ(StartKind(cam, &message), CaptureErrorKind::kNoDevice);
  EXPECT_NE(message.find("/dev/video97"), std::string::npos) << message;
  EXPECT_NE(message.find("no such video device"), std::string::npos) << message;
  EXPECT_NE(message.find("plugged in"), std::string::npos) << message;  // what to do
}

TEST(V4l2Camera, NegotiatesYuyvSetsControlsAndStreams) {
  FakeV4l2Ops fake;
  fake.AddDevice("/dev/video0", {});
  V4l2Camera cam("/dev/video0", SmallOptions(), fake);
  cam.Start();
  const auto st = fake.state("/dev/video0");
  EXPECT_TRUE(st.streaming);
  EXPECT_EQ(st.fourcc, V4L2_PIX_FMT_YUYV);
  EXPECT_EQ(st.width, 640);
  EXPECT_EQ(st.height, 480);
  EXPECT_EQ(st.fps, 30);
  EXPECT_EQ(st.controls.at(V4L2_CID_EXPOSURE_AUTO), V4L2_EXPOSURE_MANUAL);
  EXPECT_EQ(st.controls.at(V4L2_CID_AUTO_WHITE_BALANCE), 0);
  EXPECT_EQ(st.mapped, static_cast<int>(st.buffers));
  EXPECT_TRUE(cam.unset_controls().empty());
  EXPECT_EQ(cam.Info().format, PixelFormat::kYuyv);
  EXPECT_EQ(cam.Info().name, "Fake Camera");

  for (std::uint32_t s = 0; s < 10; ++s) {
    auto f = cam.Dequeue(100ms);
    ASSERT_TRUE(f);
    EXPECT_EQ(f->sequence, s);
    // The driver's timestamp (timeval, µs resolution), not the arrival time.
    EXPECT_EQ(f->timestamp_ns, fake.TimestampOf("/dev/video0", s) / 1000 * 1000);
    ASSERT_EQ(f->image.width, 640);
    ASSERT_EQ(f->image.format, PixelFormat::kYuyv);
    EXPECT_EQ(f->image.row(0)[0], FakeV4l2Pattern(s, 0, 0));
    EXPECT_EQ(f->image.row(479)[1279], FakeV4l2Pattern(s, 1279, 479));
  }
  EXPECT_EQ(cam.DroppedFrames(), 0u);
  cam.Stop();
  const auto after = fake.state("/dev/video0");
  EXPECT_FALSE(after.open);
  EXPECT_EQ(after.mapped, 0);
}

TEST(V4l2Camera, EnumeratesDevicesFormatsSizesAndRates) {
  FakeV4l2Ops fake;
  FakeV4l2DeviceConfig cfg;
  cfg.formats.push_back({V4L2_PIX_FMT_MJPEG, "Motion-JPEG", {{1280, 720}, {640, 480}}, {30}});
  fake.AddDevice("/dev/video0", cfg);
  FakeV4l2DeviceConfig meta;
  meta.capture_capable = false;
  fake.AddDevice("/dev/video1", meta);
  FakeV4l2DeviceConfig busy;
  busy.open_errno = EBUSY;
  fake.AddDevice("/dev/video2", busy);
  const auto devices = EnumerateV4l2Devices(fake);
  ASSERT_EQ(devices.size(), 3u);
  EXPECT_TRUE(devices[0].can_capture);
  ASSERT_EQ(devices[0].formats.size(), 2u);
  EXPECT_EQ(devices[0].formats[0].name, "YUYV");
  EXPECT_EQ(devices[0].formats[1].name, "MJPG");
  EXPECT_TRUE(devices[0].formats[1].compressed);
  ASSERT_EQ(devices[0].formats[0].sizes.size(), 2u);
  EXPECT_EQ(devices[0].formats[0].sizes[0].width, 640);
  EXPECT_EQ(devices[0].formats[0].sizes[0].fps, (std::vector<double>{30, 60}));
  EXPECT_FALSE(devices[1].can_capture);
  EXPECT_FALSE(devices[2].error.empty());
}

TEST(V4l2Camera, BusyDeviceIsReportedAsBusy) {
  FakeV4l2Ops fake;
  FakeV4l2DeviceConfig cfg;
  cfg.open_errno = EBUSY;
  fake.AddDevice("/dev/video0", cfg);
  V4l2Camera cam("/dev/video0", SmallOptions(), fake);
  std::string message;
  EXPECT_EQ(StartKind(cam, &message), CaptureErrorKind::kDeviceBusy);
  EXPECT_NE(message.find("/dev/video0"), std::string::npos);
  EXPECT_NE(message.find("close the other program"), std::string::npos) << message;
}

TEST(V4l2Camera, PermissionDeniedSaysWhatToDo) {
  FakeV4l2Ops fake;
  FakeV4l2DeviceConfig cfg;
  cfg.open_errno = EACCES;
  fake.AddDevice("/dev/video0", cfg);
  V4l2Camera cam("/dev/video0", SmallOptions(), fake);
  std::string message;
  EXPECT_EQ(StartKind(cam, &message), CaptureErrorKind::kPermissionDenied);
  EXPECT_NE(message.find("video' group"), std::string::npos) << message;
}

TEST(V4l2Camera, UnsupportedFormatListsWhatTheDeviceOffers) {
  FakeV4l2Ops fake;
  FakeV4l2DeviceConfig cfg;
  cfg.formats = {{V4L2_PIX_FMT_RGB24, "RGB3", {{640, 480}}, {30}}};
  fake.AddDevice("/dev/video0", cfg);
  V4l2Camera cam("/dev/video0", SmallOptions(), fake);
  std::string message;
  EXPECT_EQ(StartKind(cam, &message), CaptureErrorKind::kUnsupportedFormat);
  EXPECT_NE(message.find("RGB3"), std::string::npos) << message;
  EXPECT_NE(message.find("640x480"), std::string::npos) << message;
  EXPECT_FALSE(fake.state("/dev/video0").open);  // released after the failure
}

TEST(V4l2Camera, WrongSizeIsUnsupported) {
  FakeV4l2Ops fake;
  FakeV4l2DeviceConfig cfg;
  cfg.formats = {{V4L2_PIX_FMT_YUYV, "YUYV", {{320, 240}}, {30}}};
  fake.AddDevice("/dev/video0", cfg);
  V4l2Camera cam("/dev/video0", SmallOptions(), fake);
  EXPECT_EQ(StartKind(cam), CaptureErrorKind::kUnsupportedFormat);
}

TEST(V4l2Camera, MetadataNodeIsRefused) {
  FakeV4l2Ops fake;
  FakeV4l2DeviceConfig cfg;
  cfg.capture_capable = false;
  fake.AddDevice("/dev/video1", cfg);
  V4l2Camera cam("/dev/video1", SmallOptions(), fake);
  std::string message;
  EXPECT_EQ(StartKind(cam, &message), CaptureErrorKind::kUnsupportedFormat);
  EXPECT_NE(message.find("not a video capture device"), std::string::npos);
}

TEST(V4l2Camera, ControlsThatCannotBeSetAreReported) {
  FakeV4l2Ops fake;
  FakeV4l2DeviceConfig cfg;
  cfg.unsupported_controls = {V4L2_CID_EXPOSURE_AUTO, V4L2_CID_AUTO_WHITE_BALANCE};
  cfg.rate_settable = false;
  fake.AddDevice("/dev/video0", cfg);
  V4l2Camera cam("/dev/video0", SmallOptions(), fake);
  cam.Start();
  ASSERT_EQ(cam.unset_controls().size(), 2u);
  EXPECT_NE(cam.unset_controls()[0].find("V4L2_CID_EXPOSURE_AUTO"), std::string::npos);
  EXPECT_NE(cam.unset_controls()[0].find("Invalid argument"), std::string::npos);
  EXPECT_NE(cam.unset_controls()[1].find("V4L2_CID_AUTO_WHITE_BALANCE"), std::string::npos);
  EXPECT_EQ(cam.Info().warnings.size(), 3u);  // two controls and the frame rate
}

TEST(V4l2Camera, FallsBackToMjpegDecodedToBgr) {
  cv::Mat bgr(480, 640, CV_8UC3, cv::Scalar(40, 120, 200));
  std::vector<std::uint8_t> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", bgr, jpeg));
  FakeV4l2Ops fake;
  FakeV4l2DeviceConfig cfg;
  cfg.formats = {{V4L2_PIX_FMT_MJPEG, "Motion-JPEG", {{640, 480}}, {30}}};
  cfg.mjpeg_frame = jpeg;
  fake.AddDevice("/dev/video0", cfg);
  V4l2Camera cam("/dev/video0", SmallOptions(), fake);
  cam.Start();
  EXPECT_EQ(cam.Info().native_format, "MJPG");
  auto f = cam.Dequeue(100ms);
  ASSERT_TRUE(f);
  ASSERT_EQ(f->image.format, PixelFormat::kBgr);
  ASSERT_EQ(f->image.width, 640);
  EXPECT_NEAR(f->image.row(240)[320 * 3 + 0], 40, 3);
  EXPECT_NEAR(f->image.row(240)[320 * 3 + 1], 120, 3);
  EXPECT_NEAR(f->image.row(240)[320 * 3 + 2], 200, 3);
}

TEST(V4l2Camera, SequenceGapsAndErrorBuffersCountAsDrops) {
  FakeV4l2Ops fake;
  FakeV4l2DeviceConfig cfg;
  cfg.dropped_sequences = {3, 4, 9};
  cfg.error_sequences = {6};
  fake.AddDevice("/dev/video0", cfg);
  V4l2Camera cam("/dev/video0", SmallOptions(), fake);
  cam.Start();
  std::vector<std::uint64_t> seen;
  while (seen.size() < 8) {
    if (auto f = cam.Dequeue(100ms)) seen.push_back(f->sequence);
  }
  EXPECT_EQ(seen, (std::vector<std::uint64_t>{0, 1, 2, 5, 7, 8, 10, 11}));
  EXPECT_EQ(cam.DroppedFrames(), 4u);  // 3, 4, 9 never came; 6 came flagged as an error
}

TEST(V4l2Camera, EagainIsNotAnError) {
  FakeV4l2Ops fake;
  FakeV4l2DeviceConfig cfg;
  cfg.eagain_every = 2;
  fake.AddDevice("/dev/video0", cfg);
  V4l2Camera cam("/dev/video0", SmallOptions(), fake);
  cam.Start();
  int frames = 0;
  int empties = 0;
  for (int i = 0; i < 20; ++i) (cam.Dequeue(100ms) ? frames : empties)++;
  EXPECT_EQ(frames, 10);
  EXPECT_EQ(empties, 10);
  EXPECT_EQ(cam.DroppedFrames(), 0u);
}

TEST(V4l2Camera, NoDriverTimestampFallsBackToArrivalTime) {
  FakeV4l2Ops fake;
  FakeV4l2DeviceConfig cfg;
  cfg.driver_timestamps = false;
  fake.AddDevice("/dev/video0", cfg);
  V4l2Camera cam("/dev/video0", SmallOptions(), fake);
  cam.Start();
  const std::int64_t before = MonotonicNowNs();
  auto f = cam.Dequeue(100ms);
  ASSERT_TRUE(f);
  EXPECT_GE(f->timestamp_ns, before);
  EXPECT_LE(f->timestamp_ns, MonotonicNowNs());
}

TEST(V4l2Camera, UnpluggedMidStreamIsReported) {
  FakeV4l2Ops fake;
  FakeV4l2DeviceConfig cfg;
  cfg.unplug_after = 5;
  fake.AddDevice("/dev/video0", cfg);
  V4l2Camera cam("/dev/video0", SmallOptions(), fake);
  cam.Start();
  int frames = 0;
  try {
    for (int i = 0; i < 20; ++i) frames += cam.Dequeue(100ms) ? 1 : 0;
    FAIL() << "no error after the unplug";
  } catch (const CaptureError& e) {
    EXPECT_EQ(e.kind(), CaptureErrorKind::kUnplugged);
    EXPECT_NE(std::string(e.what()).find("/dev/video0"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("reconnect"), std::string::npos);
  }
  EXPECT_EQ(frames, 5);
  cam.Stop();  // releasing an unplugged device must not throw
  EXPECT_FALSE(fake.state("/dev/video0").open);
}

TEST(V4l2StereoSource, PairsTwoCamerasAndMeasuresSkew) {
  FakeV4l2Ops fake;
  FakeV4l2DeviceConfig left;
  left.realtime = true;
  left.jitter_ns = 500'000;
  left.seed = 1;
  left.formats = {{V4L2_PIX_FMT_YUYV, "YUYV", {{640, 480}}, {120}}};
  FakeV4l2DeviceConfig right = left;
  right.seed = 2;
  right.offset_ns = 1'500'000;
  right.dropped_sequences = {7, 8};
  fake.AddDevice("/dev/video0", left);
  fake.AddDevice("/dev/video2", right);
  V4l2Camera::Options o = SmallOptions();
  o.fps = 120;
  auto source = MakeV4l2StereoSource("/dev/video0", "/dev/video2", o, {}, fake);
  source->Start();
  EXPECT_EQ(source->Info().fps, 120);
  std::vector<StereoFrame> pairs;
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (pairs.size() < 30 && std::chrono::steady_clock::now() < deadline) {
    if (auto f = source->Next(100ms)) pairs.push_back(std::move(*f));
  }
  source->Stop();
  ASSERT_EQ(pairs.size(), 30u);
  for (const auto& f : pairs) {
    EXPECT_EQ(f.left.sequence, f.right.sequence);
    EXPECT_NE(f.left.sequence, 7u);
    EXPECT_NE(f.left.sequence, 8u);
    EXPECT_NEAR(static_cast<double>(f.skew_ns()), 1.5e6, 1.1e6);
  }
  const SourceStats st = source->Stats();
  EXPECT_EQ(st.dropped_right, 2u);
  EXPECT_GE(st.unpaired_left, 2u);
  EXPECT_NEAR(st.mean_abs_skew_ns, 1.5e6, 0.5e6);
}

TEST(V4l2StereoSource, SecondCameraFailureReleasesTheFirst) {
  FakeV4l2Ops fake;
  fake.AddDevice("/dev/video0", {});
  auto source = MakeV4l2StereoSource("/dev/video0", "/dev/video5", SmallOptions(), {}, fake);
  try {
    source->Start();
    FAIL();
  } catch (const CaptureError& e) {
    EXPECT_EQ(e.kind(), CaptureErrorKind::kNoDevice);
    EXPECT_NE(std::string(e.what()).find("/dev/video5"), std::string::npos);
  }
  EXPECT_FALSE(fake.state("/dev/video0").open);
}

TEST(V4l2StereoSource, UnplugMidCaptureSurfacesFromNext) {
  FakeV4l2Ops fake;
  FakeV4l2DeviceConfig cfg;
  cfg.realtime = true;
  cfg.formats = {{V4L2_PIX_FMT_YUYV, "YUYV", {{640, 480}}, {120}}};
  fake.AddDevice("/dev/video0", cfg);
  fake.AddDevice("/dev/video2", cfg);
  V4l2Camera::Options o = SmallOptions();
  o.fps = 120;
  auto source = MakeV4l2StereoSource("/dev/video0", "/dev/video2", o, {}, fake);
  source->Start();
  ASSERT_TRUE(source->Next(1s));
  fake.Unplug("/dev/video2");
  bool unplugged = false;
  for (int i = 0; i < 50 && !unplugged; ++i) {
    try {
      source->Next(100ms);
    } catch (const CaptureError& e) {
      unplugged = e.kind() == CaptureErrorKind::kUnplugged;
      EXPECT_NE(std::string(e.what()).find("/dev/video2"), std::string::npos);
    }
  }
  EXPECT_TRUE(unplugged);
  source->Stop();
}

TEST(V4l2StereoSource, SameDeviceTwiceIsRefused) {
  EXPECT_THROW(MakeV4l2StereoSource("/dev/video0", "/dev/video0"), InputError);
}

}  // namespace
}  // namespace facecap
