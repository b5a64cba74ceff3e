// `facecap-cli process SOURCE`: two image folders and two videos from another recorder, processed
// like a session (pipeline/offline.h ProcessSource).
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "pipeline/camera_offset.h"
#include "pipeline/offline.h"
#include "synth/performer.h"
#include "synth/synth_session.h"
#include "test_faces.h"
#include "util/error.h"

namespace facecap {
namespace {

constexpr int kFrames = 60;

// A synthetic surprise with its PNG previews (left/, right/): the images another recorder writes.
std::filesystem::path MakeSession(const std::filesystem::path& dir) {
  const LoadedFace face = LoadFace("default");
  SynthOptions o;
  o.noise_sigma = 1.0;
  o.head_motion.enabled = true;
  SyntheticPerformer performer(&face.face, PerformanceByName(face, "surprise"), o);
  SynthSessionOptions so;
  so.frames = kFrames;
  so.png_previews = true;
  so.face_spec = "default";
  WriteSynthSession(performer, so, dir);
  return dir;
}

std::string ExpectInputError(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError";
  return "";
}

TEST(ProcessSource, ImageFoldersAndVideosAreProcessedAsASessionIs) {
  const auto tmp = TestTempDir();
  const auto session = MakeSession(tmp / "session");
  ProcessOptions o;
  o.calibrate = false;
  const ProcessSummary from_session = ProcessSource(session.string(), tmp / "out_session", o);
  EXPECT_EQ(from_session.frames, static_cast<size_t>(kFrames));
  const ProcessSummary prefixed = ProcessSource("session:" + session.string(), tmp / "out_prefixed", o);
  EXPECT_EQ(prefixed.frames, from_session.frames);
  EXPECT_DOUBLE_EQ(prefixed.marker_rmse_mm, from_session.marker_rmse_mm);

  // Two image folders with the session's calibration.
  const std::string images = "images:" + (session / "left").string() + "," + (session / "right").string();
  EXPECT_NE(ExpectInputError([&] { ProcessSource(images, tmp / "x", o); }).find("--calib"), std::string::npos);
  o.calibration = session / "calib.yml";
  const ProcessSummary from_images = ProcessSource(images, tmp / "out_images", o);
  EXPECT_EQ(from_images.frames, static_cast<size_t>(kFrames));
  EXPECT_GE(from_images.tracked_fraction, 0.98);
  EXPECT_FALSE(from_images.has_truth) << "images carry no truth";
  for (const char* f : {"markers.csv", "dofs.csv", "script.fcs", "summary.json"}) {
    EXPECT_TRUE(std::filesystem::exists(tmp / "out_images" / f)) << f;
  }

  // Two Motion-JPEG videos, the right one 5 frames shorter: processed as far as both go, and
  // the notice says so.
  for (const char* side : {"left", "right"}) {
    cv::VideoWriter w((tmp / (std::string(side) + ".avi")).string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30,
                      cv::Size(640, 480));
    ASSERT_TRUE(w.isOpened()) << "this OpenCV cannot write MJPG AVI";
    const int frames = std::string(side) == "left" ? kFrames : kFrames - 5;
    for (int k = 0; k < frames; ++k) {
      char name[32];
      std::snprintf(name, sizeof name, "%06d.png", k);
      w.write(cv::imread((session / side / name).string(), cv::IMREAD_COLOR));
    }
  }
  std::vector<std::string> notices;
  const ProcessSummary from_videos = ProcessSource(
      "videos:" + (tmp / "left.avi").string() + "," + (tmp / "right.avi").string(), tmp / "out_videos", o, &notices);
  std::cout << "tracked: session " << from_session.tracked_fraction << ", images " << from_images.tracked_fraction
            << ", videos " << from_videos.tracked_fraction << "; notices:";
  for (const std::string& n : notices) std::cout << " " << n;
  std::cout << "\n";
  EXPECT_EQ(from_videos.frames, static_cast<size_t>(kFrames - 5));
  EXPECT_GE(from_videos.tracked_fraction, 0.9);
  ASSERT_FALSE(notices.empty()) << "the shorter video must be named";
  std::string all;
  for (const std::string& n : notices) all += n + "\n";
  EXPECT_NE(all.find("right"), std::string::npos) << all;

  // An offset between cameras applies to two videos only.
  ProcessOptions with_offset = o;
  with_offset.right_offset_ms = 100.0;
  EXPECT_NE(ExpectInputError([&] { ProcessSource(images, tmp / "x", with_offset); }).find("two videos"),
            std::string::npos);
  EXPECT_NE(ExpectInputError([&] { ProcessSource(session.string(), tmp / "x", with_offset); }).find("two videos"),
            std::string::npos);

  // A live source has no end; a calibration of another size is refused.
  EXPECT_NE(ExpectInputError([&] { ProcessSource("v4l2:/dev/video0,/dev/video2", tmp / "x", o); }).find("record"),
            std::string::npos);
  StereoRig other = StereoRig::Load(session / "calib.yml");
  other.left.width = other.right.width = 320;
  other.left.height = other.right.height = 240;
  other.Save(tmp / "other.yml");
  o.calibration = tmp / "other.yml";
  EXPECT_NE(ExpectInputError([&] { ProcessSource(images, tmp / "x", o); }).find("calibrated for 320x240"),
            std::string::npos);
}

// Writes frames [first, last) of a preview folder as a Motion-JPEG AVI at 30 frames/s.
void WriteVideo(const std::filesystem::path& folder, int first, int last, const std::filesystem::path& file) {
  cv::VideoWriter w(file.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30, cv::Size(640, 480));
  ASSERT_TRUE(w.isOpened()) << "this OpenCV cannot write MJPG AVI";
  for (int k = first; k < last; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "%06d.png", k);
    w.write(cv::imread((folder / name).string(), cv::IMREAD_COLOR));
  }
}

TEST(ProcessSource, TheOffsetBetweenTwoVideosIsEstimatedFromTheMarkersMotion) {
  // The right camera's clock 16 ms ahead and its video started 10 frames later: its frame j shows
  // the face at (j + 10) / 30 s + 16 ms of the left's clock, an offset of 349.3 ms.
  const auto tmp = TestTempDir();
  const LoadedFace face = LoadFace("default");
  SynthOptions so;
  so.noise_sigma = 1.0;
  so.head_motion.enabled = true;
  so.seed = 2;
  so.webcam.right_offset_ms = 16.0;
  SyntheticPerformer performer(&face.face, PerformanceByName(face, "all"), so);
  SynthSessionOptions sso;
  sso.frames = 240;
  sso.png_previews = true;
  sso.face_spec = "default";
  WriteSynthSession(performer, sso, tmp / "session");
  WriteVideo(tmp / "session" / "left", 0, 240, tmp / "left.avi");
  WriteVideo(tmp / "session" / "right", 10, 240, tmp / "right.avi");
  const double truth_ms = 10.0 * 1000.0 / 30.0 + 16.0;

  const std::string videos = "videos:" + (tmp / "left.avi").string() + "," + (tmp / "right.avi").string();
  const StereoRig rig = StereoRig::Load(tmp / "session" / "calib.yml");
  SourceSpec spec = SourceSpec::Parse(videos);
  const CameraOffsetEstimate e =
      EstimateCameraOffset(spec, rig, ColourPredicate::DefaultBlue(), TemplateForFace(face.face), 2.0);
  std::cout << e.Report() << " (truth " << truth_ms << " ms)\n";
  EXPECT_NEAR(e.offset_ms, truth_ms, 2.0);
  EXPECT_GT(e.correlation, 0.5);
  EXPECT_LE(e.epipolar_px_after, 1.05 * e.epipolar_px_before);

  // Processed with the estimate, the pairs are the frames of one instant; processed as if the
  // videos had started together, they are a third of a second apart.
  ProcessOptions o;
  o.calibrate = false;
  o.calibration = tmp / "session" / "calib.yml";
  o.estimate_offset = true;
  o.max_offset_s = 2.0;
  const ProcessSummary estimated = ProcessSource(videos, tmp / "estimated", o);
  EXPECT_NEAR(estimated.camera_offset_ms, truth_ms, 2.0);
  EXPECT_NEAR(static_cast<double>(estimated.frames), 230.0, 1.0) << "the left video's first 10 frames have no partner";
  o.estimate_offset = false;
  const ProcessSummary together = ProcessSource(videos, tmp / "together", o);
  std::cout << "tracked: with the estimated offset " << estimated.tracked_fraction << ", without "
            << together.tracked_fraction << "\n";
  EXPECT_GE(estimated.tracked_fraction, 0.98);
  EXPECT_LT(together.tracked_fraction, 0.5) << "a third of a second apart, the pairs do not match";

  // A still performer gives nothing to correlate.
  SynthOptions still = so;
  still.head_motion.enabled = false;
  SyntheticPerformer statue(&face.face, PerformanceByName(face, "neutral"), still);
  sso.frames = 60;
  WriteSynthSession(statue, sso, tmp / "still");
  WriteVideo(tmp / "still" / "left", 0, 60, tmp / "still_left.avi");
  WriteVideo(tmp / "still" / "right", 0, 60, tmp / "still_right.avi");
  const std::string still_videos =
      "videos:" + (tmp / "still_left.avi").string() + "," + (tmp / "still_right.avi").string();
  const std::string why = ExpectInputError([&] {
    EstimateCameraOffset(SourceSpec::Parse(still_videos), rig, ColourPredicate::DefaultBlue(),
                         TemplateForFace(face.face), 1.0);
  });
  EXPECT_NE(why.find("move the head"), std::string::npos) << why;
}

}  // namespace
}  // namespace facecap
