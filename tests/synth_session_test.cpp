// The synthetic session folder (synth/synth_session.h): readable, and holding the exact bytes.
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "capture/session_reader.h"
#include "synth/performer.h"
#include "synth/synth_session.h"
#include "synth_test_util.h"
#include "tracking/stereo_rig.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/json_util.h"

namespace facecap {
namespace {

using synth_test::DefaultFace;

TEST(SynthSession, WritesAReadableFolder) {
  const LoadedFace& face = DefaultFace();
  SynthOptions o;
  o.noise_sigma = 1.0;
  SyntheticPerformer p(&face.face, PerformanceByName(face, "anger"), o);
  const std::filesystem::path dir = synth_test::TestDir("synth_session");
  SynthSessionOptions so;
  so.frames = 3;
  so.face_spec = "default";
  so.performance_name = "anger";
  const SynthSessionSummary summary = WriteSynthSession(p, so, dir);
  EXPECT_EQ(summary.frames, 3);
  const Json doc = ParseJson(ReadTextFile(dir / "synth.json"), "synth.json");
  CheckFormat(doc, "facecap.synth", 1, "synth.json");
  EXPECT_EQ(doc["frames"], 3);
  EXPECT_EQ(doc["rig"]["cameras"].size(), 2u);
  EXPECT_NEAR(doc["rig"]["cameras"][1]["T"][1].get<double>(), -150.0, 1e-9);
  EXPECT_EQ(doc["markers"].size(), 13u);
  const SessionReader reader(dir);
  EXPECT_EQ(reader.size(), 3u);
  EXPECT_TRUE(reader.report().complete);
  EXPECT_EQ(reader.metadata().calibration, "calib.yml");
  const StereoRig calib = StereoRig::Load(dir / "calib.yml");
  EXPECT_NEAR(calib.baseline_mm(), 150.0, 1e-9);
  std::ifstream truth(dir / "ground_truth.csv");
  std::string line;
  int rows = 0;
  std::getline(truth, line);
  EXPECT_EQ(line.rfind("frame,time_s,marker,name,world_x", 0), 0u);
  while (std::getline(truth, line)) ++rows;
  EXPECT_EQ(rows, 3 * 13);
  std::ifstream dofs(dir / "dofs_truth.csv");
  rows = 0;
  while (std::getline(dofs, line)) ++rows;
  EXPECT_EQ(rows, 1 + 3);
  EXPECT_TRUE(std::filesystem::exists(dir / "head_pose_truth.csv"));
}

TEST(SynthSession, SessionFramesHoldTheExactBytes) {
  const LoadedFace& face = DefaultFace();
  SyntheticPerformer p(&face.face, PerformanceByName(face, "neutral"), SynthOptions{});
  const std::filesystem::path dir = synth_test::TestDir("synth_session_raw");
  SynthSessionOptions so;
  so.frames = 1;
  so.png_previews = true;
  WriteSynthSession(p, so, dir);
  SynthFrame frame;
  p.Render(0, &frame);
  const std::optional<StereoFrame> replayed = SessionReader(dir).Read(0);
  ASSERT_TRUE(replayed.has_value());
  EXPECT_EQ(replayed->left.image.data, frame.stereo.left.image.data);
  EXPECT_EQ(replayed->right.image.data, frame.stereo.right.image.data);
  EXPECT_EQ(replayed->left.timestamp_ns, frame.stereo.left.timestamp_ns);
  const cv::Mat img = cv::imread((dir / "left" / "000000.png").string(), cv::IMREAD_COLOR);
  EXPECT_EQ(img.cols, 640);
}

}  // namespace
}  // namespace facecap
