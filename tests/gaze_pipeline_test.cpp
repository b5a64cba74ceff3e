// Gaze from the images end to end: the synthetic performer looks about (saccades between
// fixations) while it makes expressions and moves its head; the pipeline's gaze DOFs against the
// gaze it rendered.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "pipeline/offline.h"
#include "pipeline/pipeline.h"
#include "synth/performer.h"
#include "synth/stereo_rig.h"
#include "synth/synth_session.h"
#include "test_faces.h"
#include "test_sessions.h"
#include "util/csv.h"

namespace facecap {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

double Percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(q * static_cast<double>(v.size() - 1))];
}

struct GazeRun {
  std::vector<double> errors_deg;   // solved frames
  double largest_solved_deg = 0.0;  // the largest gaze angle solved
  double truth_range_deg = 0.0;     // the largest gaze angle rendered
  int solved = 0, measured = 0;
  double worst_centre_mm = 0.0;  // the calibrated eye centres against the rendered ones
  std::string neutral_status;
};

// `pupils`: false renders the eyeballs white all over (no iris, no pupil to see).
GazeRun RunGaze(bool pupils, std::int64_t frames) {
  const LoadedFace face = LoadFace("default");
  const FaceModel& f = face.face;
  FaceModel rendered = f;
  if (!pupils) {
    for (EyeSpec& eye : rendered.rig.eyes) eye.iris_radius = eye.pupil_radius = 0.0;
  }
  SynthOptions o;
  o.noise_sigma = 2.0;
  o.gaze.enabled = true;
  SyntheticPerformer performer(&rendered, PerformanceByName(face, "all"), o);
  Pipeline pipeline(&face, CalibrationOf(performer.rig()), ColourPredicate::DefaultBlue(), TemplateForFace(f));
  GazeRun run;
  const Eigen::Index yd = std::max(0, f.GazeYawDof()), pd = std::max(0, f.GazePitchDof());
  SynthFrame frame;
  for (std::int64_t k = 0; k < frames; ++k) {
    performer.Render(k, &frame);
    const FrameRecord r = pipeline.Process(frame.stereo);
    if (r.status.find("neutral captured") != std::string::npos) run.neutral_status = r.status;
    if (r.outcome != FrameOutcome::kSolved) continue;
    ++run.solved;
    run.measured += r.gaze.valid;
    const Eigen::VectorXd truth = frame.truth.dofs;
    const double yaw = truth[yd], pitch = truth[pd];
    run.truth_range_deg = std::max(run.truth_range_deg, std::hypot(yaw, pitch) * kDeg);
    run.largest_solved_deg = std::max(run.largest_solved_deg, std::hypot(r.dofs[yd], r.dofs[pd]) * kDeg);
    run.errors_deg.push_back(std::hypot(r.dofs[yd] - yaw, r.dofs[pd] - pitch) * kDeg);
    if (const EyeTracker* eyes = pipeline.eye_tracker()) {
      for (size_t e = 0; e < eyes->eyes().size(); ++e) {
        const Eigen::Vector3d solved = r.head_from_world.inverse() * eyes->eyes()[e].centre_in_head;
        const Eigen::Vector3d rendered = frame.truth.world_from_head * (f.rig.eyes[e].centre * f.mm_per_unit);
        run.worst_centre_mm = std::max(run.worst_centre_mm, (solved - rendered).norm());
      }
    }
  }
  return run;
}

TEST(GazeFromImages, FollowsTheEyesThroughExpressionsAndHeadMotion) {
  // 8 s: the neutral, then saccades across ±20° yaw and ±12° pitch through happiness and
  // sadness, the head turning and swaying, 2 grey levels of sensor noise.
  const GazeRun run = RunGaze(/*pupils=*/true, 240);
  ASSERT_GT(run.solved, 200);
  EXPECT_GT(run.truth_range_deg, 10.0) << "the performer must look about";
  EXPECT_GE(run.measured, run.solved - 3) << "pupils lost in more than three frames";
  EXPECT_LT(Percentile(run.errors_deg, 0.5), 2.0);
  EXPECT_LT(Percentile(run.errors_deg, 0.95), 5.0);
  // The neutral placed each eye's centre of rotation where the performer's is.
  EXPECT_LT(run.worst_centre_mm, 1.5);
  EXPECT_EQ(run.neutral_status, "neutral captured");
}

TEST(GazeFromImages, EyesWithoutPupilsLeaveTheGazeAtRestAndSaySo) {
  // Eyeballs white all over: no pupil anywhere, the gaze held at its rest value, and the
  // neutral's message names both eyes.
  const GazeRun run = RunGaze(/*pupils=*/false, 60);
  ASSERT_GT(run.solved, 20);
  EXPECT_EQ(run.measured, 0);
  EXPECT_EQ(run.largest_solved_deg, 0.0);
  EXPECT_NE(run.neutral_status.find("left eye's pupil was seen by both cameras in 0 neutral frames"), std::string::npos)
      << run.neutral_status;
  EXPECT_NE(run.neutral_status.find("right eye"), std::string::npos) << run.neutral_status;
}

// `frames` of `performance` with the eyes looking about (and blinking), noise 2 and head motion,
// written as a session and processed with the default options.
ProcessSummary ProcessLookingAbout(const std::string& performance, std::int64_t frames, bool blinks,
                                   std::filesystem::path* out_dir = nullptr) {
  const LoadedFace face = LoadFace("default");
  SynthOptions o;
  o.noise_sigma = 2.0;
  o.gaze.enabled = true;
  o.blinks.enabled = blinks;
  SyntheticPerformer performer(&face.face, PerformanceByName(face, performance), o);
  return WriteAndProcess(performer, frames, out_dir);
}

TEST(GazeFromImages, BlinksAreFoundWithinAFrameOfTheirOnset) {
  // 12 s of the six expressions with the eyes looking about and blinking every 1.5–5 s, the head
  // moving: each blink found within one frame of when its lids pass half closed, none found
  // that was not there, and the lids' DOFs follow the truth.
  ASSERT_TRUE(LoadFace("default").face.HasLids());
  const ProcessSummary s = ProcessLookingAbout("all", 360, /*blinks=*/true);
  EXPECT_GE(s.true_blinks, 2);
  EXPECT_GE(s.blink_f1, 0.97) << s.matched_blinks << " of " << s.true_blinks << " true, " << s.solved_blinks
                              << " solved";
  EXPECT_LT(s.blink_closure_rmse, 0.25);
  EXPECT_LT(s.gaze_error_deg_median, 2.0) << "the gaze held through the blinks";
}

TEST(GazeFromImages, AnOpenEyeLookingUpTowardTheNoseIsNotReadHalfShut) {
  // 18 s of the six expressions with the eyes looking about (±20° yaw, ±12° pitch), no blink:
  // looking up toward the nose the upper lid's arch covers part of the pupil's upper half, which
  // against the neutral's (looking ahead) read about half shut; against what the open eye shows
  // at the measured gaze it reads open.
  std::filesystem::path out;
  const ProcessSummary s = ProcessLookingAbout("all", 540, /*blinks=*/false, &out);
  EXPECT_EQ(s.solved_blinks, 0);
  const CsvTable dofs = ReadCsvTable(out / "dofs.csv");
  double most = 0.0;
  for (const char* lid : {"blink_L", "blink_R"}) {
    const int c = dofs.RequireColumn(lid);
    for (std::size_t row = 0; row < dofs.rows.size(); ++row) most = std::max(most, dofs.Number(row, c));
  }
  EXPECT_LT(most, 0.45) << "the most closed an open eye was read (0.60 against the neutral's share)";
  EXPECT_LT(s.blink_closure_rmse, 0.07);
}

TEST(GazeFromImages, ProcessScoresTheGazeAgainstTheTruth) {
  const ProcessSummary s = ProcessLookingAbout("happiness", 120, /*blinks=*/false);
  EXPECT_GE(s.gaze_measured_fraction, 0.97);
  EXPECT_GE(s.gaze_error_deg_median, 0.0);
  EXPECT_LT(s.gaze_error_deg_median, 2.0);
  EXPECT_LT(s.gaze_error_deg_p95, 5.0);
  const auto json = s.ToJson();
  ASSERT_TRUE(json.contains("gaze_error_deg")) << json.dump();
  EXPECT_DOUBLE_EQ(json["gaze_error_deg"]["median"].get<double>(), s.gaze_error_deg_median);
}

TEST(GazeFromImages, ALampTurnedDownAndAsideDoesNotShutTheEyes) {
  // 6 s of happiness with the eyes looking about and no blink; from 2.5 s the light dims and
  // turns to the other side (0.5 s), which shades one eye's socket, and the skin looks darker
  // under it. The irises then stand out of their rings by half the neutral's contrast on the
  // shaded side, but the pupils stay black: the eyes stay open (judged by the neutral's contrast
  // alone, the shaded eye was shut from then on).
  const LoadedFace face = LoadFace("default");
  SynthOptions o;
  o.noise_sigma = 2.0;
  o.gaze.enabled = true;
  o.DimAndTurnTheLight(2.5, 0.7);
  SyntheticPerformer performer(&face.face, PerformanceByName(face, "happiness"), o);
  const ProcessSummary s = WriteAndProcess(performer, 180);
  EXPECT_EQ(s.true_blinks, 0);
  EXPECT_EQ(s.solved_blinks, 0);
  EXPECT_LT(s.blink_closure_rmse, 0.1);
  EXPECT_GE(s.gaze_measured_fraction, 0.95);
}

}  // namespace
}  // namespace facecap
