// The processing pipeline end to end on synthetic sessions with ground truth.
#include "pipeline/offline.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>

#include "capture/session_reader.h"
#include "muscle/script.h"
#include "synth/performer.h"
#include "synth/stereo_rig.h"
#include "synth/synth_session.h"
#include "test_faces.h"
#include "test_sessions.h"
#include "util/error.h"
#include "util/file_util.h"

namespace facecap {
namespace {

std::filesystem::path MakeSession(const std::filesystem::path& base, const std::string& performance,
                                  std::int64_t frames, double noise, bool head_motion, const std::string& name,
                                  double marker_mm = 8.0) {
  const LoadedFace face = LoadFace("default");
  SynthOptions o;
  o.noise_sigma = noise;
  o.head_motion.enabled = head_motion;
  o.marker_diameter_mm = marker_mm;
  o.seed = 3;
  SyntheticPerformer performer(&face.face, PerformanceByName(face, performance), o);
  SynthSessionOptions so;
  so.frames = frames;
  so.face_spec = "default";
  so.performance_name = performance;
  const auto dir = base / name;
  WriteSynthSession(performer, so, dir);
  return dir;
}

TEST(Pipeline, TracksSolvesAndWritesASyntheticPerformance) {
  const auto tmp = TestTempDir();
  const auto session = MakeSession(tmp, "happiness", 150, 1.0, true, "session");
  const auto out = tmp / "out";
  const ProcessSummary s = ProcessSession(session, out, ProcessOptions{});
  EXPECT_EQ(s.frames, 150u);
  EXPECT_GT(s.tracked_fraction, 0.9);
  ASSERT_TRUE(s.has_truth);
  EXPECT_LT(s.marker_rmse_mm, 4.0);
  EXPECT_LT(s.mesh_rmse_mm, 3.0);
  EXPECT_GT(s.apex_frames, 0);
  EXPECT_GT(s.fps, 0.0);
  // The head pose follows the true one once the fixed offset between the two head frames is out.
  EXPECT_GE(s.head_rotation_deg, 0.0);
  EXPECT_LT(s.head_rotation_deg, 1.5);
  EXPECT_LT(s.head_position_mm, 2.0);
  for (const char* f : {"markers.csv", "dofs.csv", "head_pose.csv", "script.fcs", "expression.csv", "template.json",
                        "rbf.json", "summary.json"}) {
    EXPECT_TRUE(std::filesystem::exists(out / f)) << f;
  }
  // The script plays back on the face; the template carries the neutral reference.
  const Script script = LoadScript(out / "script.fcs");
  EXPECT_GT(script.times.size(), 50u);
  MarkerTemplate saved = MarkerTemplate::Load(out / "template.json");
  EXPECT_TRUE(saved.neutral.valid);
  // The per-axis noise of each marker is kept, depth (the head frame's z) the noisiest.
  ASSERT_EQ(saved.neutral.axis_spread_mm.cols(), saved.size());
  EXPECT_GT(saved.neutral.axis_spread_mm.minCoeff(), 0.0);
  EXPECT_GT(saved.neutral.axis_spread_mm.row(2).sum(), saved.neutral.axis_spread_mm.row(0).sum());
  nlohmann::json doc = nlohmann::json::parse(saved.ToJson());
  doc["markers"][1]["neutral_axis_spread_mm"] = {0.1, -0.2, 0.3};
  try {
    MarkerTemplate::FromJson(doc.dump(), "t.json");
    ADD_FAILURE() << "a negative spread was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("t.json.markers[1].neutral_axis_spread_mm"), std::string::npos) << e.what();
  }
  // The spread survives saving and loading; given for only some markers, it is refused.
  const MarkerTemplate again = MarkerTemplate::FromJson(saved.ToJson(), "t.json");
  EXPECT_TRUE(again.neutral.axis_spread_mm.isApprox(saved.neutral.axis_spread_mm, 1e-9));
  doc["markers"][1].erase("neutral_axis_spread_mm");
  EXPECT_THROW(MarkerTemplate::FromJson(doc.dump(), "t.json"), InputError);
  // A template saved before the per-axis spread was kept still loads, without it.
  for (auto& m : doc["markers"]) m.erase("neutral_axis_spread_mm");
  const MarkerTemplate older = MarkerTemplate::FromJson(doc.dump(), "t.json");
  EXPECT_TRUE(older.neutral.valid);
  EXPECT_EQ(older.neutral.axis_spread_mm.size(), 0);
  // The filter takes its noise from the template's neutral: told the markers are 30× quieter
  // than captured, it follows each measurement and the still face jitters more.
  MarkerTemplate quieter = saved;
  quieter.neutral.axis_spread_mm /= 30.0;
  quieter.Save(tmp / "quieter.json");
  saved.Save(tmp / "as_captured.json");
  ProcessOptions with_template;
  with_template.marker_template = tmp / "as_captured.json";
  const ProcessSummary captured = ProcessSession(session, tmp / "as_captured", with_template);
  with_template.marker_template = tmp / "quieter.json";
  const ProcessSummary followed = ProcessSession(session, tmp / "quieter", with_template);
  EXPECT_GT(captured.static_jitter_mm, 0.0);
  EXPECT_GT(followed.static_jitter_mm, 1.25 * captured.static_jitter_mm);
  // Smiling moves the zygomatic major: the solved contraction at the apex is clearly > 0.
  const LoadedFace face = LoadFace("default");
  const int zyg = face.face.DofIndex("zygomatic_major_L");
  double peak = 0.0;
  for (const Eigen::VectorXd& v : script.values) peak = std::max(peak, v[zyg]);
  EXPECT_GT(peak, 0.3 * face.presets.dofs[face.presets.Index("happiness")][zyg]);

  // Per-marker errors, in template order, and the error before the filter: the tracker does not
  // depend on the filter, so without one the filtered error is the raw error, and the raw error
  // is the same as with the default filter.
  ASSERT_EQ(s.markers.size(), face.face.rig.markers.size());
  for (size_t j = 0; j < s.markers.size(); ++j) {
    EXPECT_EQ(s.markers[j].name, face.face.rig.markers[j].name);
    EXPECT_GT(s.markers[j].found, 0.5);
    EXPECT_LE(s.markers[j].found, 1.0);
    EXPECT_GT(s.markers[j].raw_rmse_mm, 0.0);
  }
  EXPECT_GT(s.raw_marker_rmse_mm, 0.0);
  ProcessOptions unfiltered;
  unfiltered.pipeline.filter.kind = FilterKind::kNone;
  const ProcessSummary u = ProcessSession(session, tmp / "unfiltered", unfiltered);
  EXPECT_NEAR(u.marker_rmse_mm, u.raw_marker_rmse_mm, 1e-9);
  EXPECT_NEAR(u.raw_marker_rmse_mm, s.raw_marker_rmse_mm, 1e-9);
  EXPECT_NE(u.marker_rmse_mm, s.marker_rmse_mm);
  EXPECT_TRUE(Json::parse(ReadTextFile(out / "summary.json")).contains("markers"));
}

TEST(Pipeline, ATakeWithoutAStillStretchHasNoStaticJitter) {
  // Static jitter is measured over the still stretches of the truth; a take without one says so
  // rather than reporting a jitter of 0.
  ProcessSummary s;
  s.has_truth = true;
  EXPECT_EQ(s.ToJson()["static_jitter_mm"], "none");
  s.static_jitter_mm = 0.12;
  EXPECT_DOUBLE_EQ(s.ToJson()["static_jitter_mm"].get<double>(), 0.12);
  s.static_jitter_mm = 0.0;
  EXPECT_DOUBLE_EQ(s.ToJson()["static_jitter_mm"].get<double>(), 0.0) << "a perfectly still take is 0, not none";
}

TEST(Pipeline, FramesWithoutMarkersNeverInitialiseAndSayWhy) {
  const auto session = MakeSession(TestTempDir(), "neutral", 5, 0.0, false, "blank", /*marker_mm=*/0.5);
  const LoadedFace face = LoadFace("default");
  const SessionReader reader(session);
  Pipeline pipeline(&face, StereoRig::Load(session / "calib.yml"), ColourPredicate::DefaultBlue(),
                    TemplateForFace(face.face));
  for (std::size_t i = 0; i < reader.size(); ++i) {
    const FrameRecord r = pipeline.Process(*reader.Read(i));
    EXPECT_FALSE(r.tracking);
    EXPECT_NE(r.status.find("waiting for 13 markers"), std::string::npos) << r.status;
    EXPECT_EQ(r.outcome, FrameOutcome::kNotTracking);
    EXPECT_TRUE(r.dofs.allFinite());
  }
}

TEST(Pipeline, MismatchedCalibrationAndTemplateAreRefused) {
  const auto tmp = TestTempDir();
  const auto session = MakeSession(tmp, "neutral", 3, 0.0, false, "small");
  // A calibration for another image size (another rig).
  StereoRig other = StereoRig::PaperDefault();
  other.left.width = other.right.width = 1280;
  other.left.height = other.right.height = 720;
  other.Save(tmp / "other.yml");
  ProcessOptions o;
  o.calibration = tmp / "other.yml";
  try {
    ProcessSession(session, tmp / "out", o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("another rig"), std::string::npos) << e.what();
  }
  // A template made for another face.
  const LoadedFace geo = LoadTestFace("geoface");
  const LoadedFace face = LoadFace("default");
  MarkerTemplate t = TemplateForFace(geo.face);
  EXPECT_THROW(Pipeline(&face, StereoRig::PaperDefault(), ColourPredicate::DefaultBlue(), t), InputError);
  // A bad calibration file.
  std::ofstream(tmp / "bad.yml") << "%YAML:1.0\nK1: 3\n";
  o.calibration = tmp / "bad.yml";
  EXPECT_THROW(ProcessSession(session, tmp / "out2", o), InputError);
}

TEST(Pipeline, AMarkerLostForTwoSecondsIsHeldThenRecovered) {
  // A hand crosses the face: markers under it are lost, keep their last position, come back.
  const LoadedFace face = LoadFace("default");
  SynthOptions o;
  o.head_motion.enabled = false;
  o.hand.enabled = true;
  o.hand.start_s = 1.5;
  o.hand.duration_s = 2.0;
  SyntheticPerformer performer(&face.face, PerformanceByName(face, "neutral"), o);
  SynthSessionOptions so;
  so.frames = 150;
  const auto dir = TestTempDir() / "hand";
  WriteSynthSession(performer, so, dir);
  const SessionReader reader(dir);
  Pipeline pipeline(&face, StereoRig::Load(dir / "calib.yml"), ColourPredicate::DefaultBlue(),
                    TemplateForFace(face.face));
  int max_lost = 0;
  FrameRecord last;
  for (std::size_t i = 0; i < reader.size(); ++i) {
    last = pipeline.Process(*reader.Read(i));
    int lost = 0;
    for (bool l : last.lost) lost += l;
    max_lost = std::max(max_lost, lost);
    EXPECT_TRUE(last.world_mm.allFinite()) << "lost markers keep their last position";
  }
  EXPECT_GT(max_lost, 0) << "the hand must hide some markers";
  EXPECT_TRUE(last.tracking);
  int lost_at_end = 0;
  for (bool l : last.lost) lost_at_end += l;
  EXPECT_EQ(lost_at_end, 0) << "every marker is recovered after the hand has passed";
}

TEST(Pipeline, AJumpOfTheWholeHeadIsRecoveredByReinitialising) {
  // A looping performance (as the live demo and the soak play it) or a cut in a video: the head
  // jumps between two frames, further than the search regions reach. The tracker must not stay
  // with markers lost: a second and a half after the jump every marker is tracked again.
  // (30 frames/s keeps the sanitizer build's run short.)
  const LoadedFace face = LoadFace("default");
  SynthOptions o;
  o.fps = 30.0;
  o.noise_sigma = 1.0;
  SyntheticPerformer performer(&face.face, PerformanceByName(face, "all"), o);
  Pipeline pipeline(&face, CalibrationOf(performer.rig()), ColourPredicate::DefaultBlue(), TemplateForFace(face.face));
  SynthFrame frame;
  auto lost_count = [](const FrameRecord& r) {
    return static_cast<int>(std::count(r.lost.begin(), r.lost.end(), true));
  };
  FrameRecord r;
  std::int64_t t = 0;
  auto process = [&](std::int64_t k) {
    performer.Render(k, &frame);
    frame.stereo.left.timestamp_ns = frame.stereo.right.timestamp_ns = t++ * 1'000'000'000LL / 30;
    r = pipeline.Process(frame.stereo);
  };
  for (std::int64_t k = 0; k < 40; ++k) process(k);
  ASSERT_TRUE(r.neutral_ready) << r.status;
  // The end of the performance, then the jump back to its start.
  const std::int64_t end = performer.NaturalFrameCount() - 1;
  const Eigen::Isometry3d before = performer.WorldFromHeadAt(static_cast<double>(end) / 30.0);
  const Eigen::Isometry3d after = performer.WorldFromHeadAt(0.0);
  ASSERT_GT((after.translation() - before.translation()).norm(), 5.0) << "the jump must leave the search regions";
  for (std::int64_t k = end - 20; k <= end; ++k) process(k);
  int worst_late = 0;
  for (std::int64_t k = 0; k < 60; ++k) {
    process(k);
    if (k >= 45) worst_late = std::max(worst_late, lost_count(r));
  }
  EXPECT_LE(worst_late, 1) << "markers still lost 1.5 s after the jump: " << r.status;
}

TEST(Pipeline, BlueDistractorsAndALightingAndSkinChangeCauseNoLabelSwaps) {
  // Blue discs on the wall behind the head (same colour class as the stickers), head motion,
  // and mid-sequence the light dims and turns while the skin reads darker.
  const LoadedFace face = LoadFace("default");
  SynthOptions o;
  o.noise_sigma = 2.0;
  o.head_motion.enabled = true;
  o.blue_distractors = 12;
  o.seed = 5;
  o.DimAndTurnTheLight(2.0, 0.7);
  SyntheticPerformer performer(&face.face, PerformanceByName(face, "surprise"), o);
  ASSERT_EQ(performer.distractors().size(), 12u);
  const ProcessSummary s = WriteAndProcess(performer, 150);
  ASSERT_TRUE(s.has_truth);
  EXPECT_EQ(s.label_swaps, 0);
  // Measured 1.000 and 0.60 mm (the old below-nose anchor, which the nose hid from the upper
  // camera, gave a tracked fraction of 0.989).
  EXPECT_GE(s.tracked_fraction, 0.995);
  EXPECT_LT(s.marker_rmse_mm, 1.0);
}

TEST(Pipeline, TheFindableTrackedFractionLeavesOutWhatTheHandHides) {
  // A hand across the mouth: the markers it hides cannot be found, so tracked_fraction falls
  // below 1; findable_tracked_fraction counts only the marker-frames the truth has at least half
  // seen in both views, and every one of those must be found.
  const LoadedFace face = LoadFace("default");
  SynthOptions o;
  o.noise_sigma = 1.0;
  o.hand.enabled = true;
  o.hand.start_s = 1.5;
  o.hand.duration_s = 1.2;
  o.hand.from_mm.y() = o.hand.to_mm.y() = 45.0;
  SyntheticPerformer performer(&face.face, PerformanceByName(face, "happiness"), o);
  const ProcessSummary s = WriteAndProcess(performer, 120);
  ASSERT_TRUE(s.has_truth);
  EXPECT_LT(s.tracked_fraction, 0.99) << "the hand must hide markers (else the test proves nothing)";
  EXPECT_GE(s.findable_tracked_fraction, 0.995);
  EXPECT_LE(s.findable_tracked_fraction, 1.0);
  EXPECT_EQ(s.label_swaps, 0);
  EXPECT_TRUE(s.ToJson().contains("findable_tracked_fraction"));
}

TEST(Pipeline, TheTrackerFollowsTheOpenJawWhileSurpriseRaisesTheForeheadAnchor) {
  // Surprise raises the forehead anchor 7.8 mm (frontalis) and drops the chin 21 mm (jaw). The
  // tracker's head model predicts lost markers and gates every marker in the head frame; fitted
  // to all four anchors it tilts with the forehead, and the chin, judged by its distance from
  // its neutral place alone, fell outside the gate and stayed lost (measured, seed 1: chin found
  // 0.94 with 57 label swaps; seeds 2 and 3: 0.66 and 0.64). Leaving out the moved anchor keeps
  // every marker (1.000 on the three seeds), and so does following the chin from frame to frame
  // (TrackerOptions::max_excursion_mm): either protection on its own holds the chin.
  const LoadedFace face = LoadFace("default");
  SynthOptions o;
  o.noise_sigma = 2.0;
  o.head_motion.enabled = true;
  o.seed = 2;
  SyntheticPerformer performer(&face.face, PerformanceByName(face, "surprise"), o);
  SynthSessionOptions so;
  so.face_spec = "default";
  const auto tmp = TestTempDir();
  WriteSynthSession(performer, so, tmp / "session");
  auto chin_found = [](const ProcessSummary& s) {
    for (const auto& m : s.markers) {
      if (m.name == "chin") return m.found;
    }
    ADD_FAILURE() << "no chin in the summary";
    return 0.0;
  };
  const ProcessSummary robust = ProcessSession(tmp / "session", tmp / "robust", ProcessOptions{});
  ASSERT_TRUE(robust.has_truth);
  EXPECT_GE(robust.tracked_fraction, 0.995);
  EXPECT_GE(chin_found(robust), 0.99);
  EXPECT_EQ(robust.label_swaps, 0);
  EXPECT_LT(robust.mesh_rmse_mm, 1.0);
  // The same session with every anchor kept in the head model (and the head frame), and then
  // also with a marker judged by its neutral place alone.
  ProcessOptions plain;
  plain.pipeline.anchor_outlier_mm = 0.0;
  const ProcessSummary all_anchors = ProcessSession(tmp / "session", tmp / "plain", plain);
  EXPECT_GE(chin_found(all_anchors), 0.99);
  EXPECT_EQ(all_anchors.label_swaps, 0);
  EXPECT_GT(all_anchors.mesh_rmse_mm, robust.mesh_rmse_mm);
  plain.pipeline.tracker.max_excursion_mm = plain.pipeline.tracker.max_neutral_deviation_mm;
  const ProcessSummary neutral_gate = ProcessSession(tmp / "session", tmp / "neutral_gate", plain);
  EXPECT_LT(chin_found(neutral_gate), 0.9);
}

TEST(Pipeline, AnchorsLostHoldTheDofsUntilThreeReturn) {
  // True 3-D markers straight into the solver stages: the neutral second, then frames where two
  // of the four anchors are missing (no head frame: DOFs held), then all back.
  const LoadedFace face = LoadFace("default");
  SynthOptions o;
  o.head_motion.enabled = true;
  SyntheticPerformer performer(&face.face, PerformanceByName(face, "happiness"), o);
  Pipeline pipeline(&face, StereoRig::PaperDefault(), ColourPredicate::DefaultBlue(), TemplateForFace(face.face));
  const MarkerTemplate& t = pipeline.marker_template();
  const std::vector<int> anchors = t.AnchorIndices();
  ASSERT_EQ(anchors.size(), 4u);
  SynthFrame frame;
  FrameRecord r;
  Eigen::VectorXd held;
  Eigen::Isometry3d held_pose = Eigen::Isometry3d::Identity();
  for (std::int64_t k = 0; k < 75; ++k) {
    performer.Render(k, &frame);
    Eigen::Matrix3Xd world(3, t.size());
    for (int m = 0; m < t.size(); ++m) world.col(m) = frame.truth.markers[m].point_in_world;
    std::vector<bool> found(static_cast<size_t>(t.size()), true);
    const bool hide = k >= 50 && k < 60;
    if (hide) found[anchors[0]] = found[anchors[1]] = false;
    r = pipeline.ProcessMarkers(world, found, frame.truth.time_s);
    if (!r.neutral_ready) {
      EXPECT_EQ(r.outcome, FrameOutcome::kNeutralCapture) << k << ": " << r.status;
    }
    if (k == 49) {
      ASSERT_TRUE(r.neutral_ready) << r.status;
      EXPECT_EQ(r.outcome, FrameOutcome::kSolved) << r.status;
      held = r.dofs;
      held_pose = r.head_from_world;
      EXPECT_GT(held_pose.translation().norm(), 100.0) << "a pose in front of the cameras, not the identity";
    }
    if (hide) {
      EXPECT_EQ(r.outcome, FrameOutcome::kHeadFrameLost) << r.status;
      EXPECT_TRUE(r.head_from_world.isApprox(held_pose)) << "the head pose is held with the DOFs";
      EXPECT_EQ(r.dofs, held) << "DOFs are held while the head frame is lost";
      EXPECT_TRUE(r.dofs.allFinite());
    }
  }
  EXPECT_EQ(r.outcome, FrameOutcome::kSolved) << r.status;
  EXPECT_GT((r.dofs - held).norm(), 1e-3) << "solving resumes once three anchors are back";
}

TEST(Pipeline, AnAnchorLostWhileTheExpressionMovesAnotherKeepsTheHeadFrame) {
  // Sadness raises the forehead anchor 5 mm, so the head frame leaves it out (FitRigidRobust)
  // and rests on the other three. When one of those is lost (a hand over an eye corner) only
  // three anchors remain, the raised forehead among them: fitted to its neutral place it tilted
  // the frame, moved the chin 5.6 mm and turned the solved sadness into anger. True markers, a
  // turned head, no noise.
  const LoadedFace face = LoadFace("default");
  Pipeline pipeline(&face, StereoRig::PaperDefault(), ColourPredicate::DefaultBlue(), TemplateForFace(face.face));
  const MarkerTemplate& t = pipeline.marker_template();
  const auto index = [&t](const std::string& name) {
    for (int m = 0; m < t.size(); ++m) {
      if (t.markers[m].name == name) return m;
    }
    ADD_FAILURE() << "no marker " << name;
    return 0;
  };
  const int forehead = index("forehead"), eye = index("left_outer_eye"), chin = index("chin");
  ASSERT_TRUE(t.markers[forehead].anchor && t.markers[eye].anchor);
  int sadness = -1;
  for (size_t p = 0; p < face.presets.names.size(); ++p) {
    if (face.presets.names[p] == "sadness") sadness = static_cast<int>(p);
  }
  ASSERT_GE(sadness, 0);
  const Eigen::VectorXd neutral = face.face.NeutralDofs();
  const Eigen::VectorXd sad = face.presets.dofs[static_cast<size_t>(sadness)];
  Eigen::Isometry3d world_from_head = Eigen::Isometry3d::Identity();
  world_from_head.rotate(Eigen::AngleAxisd(0.2, Eigen::Vector3d(0.3, 1.0, 0.1).normalized()));
  world_from_head.translation() = Eigen::Vector3d(20.0, -10.0, 950.0);
  const FaceDeformer& deformer = pipeline.deformer();
  Eigen::Matrix3Xd positions;
  auto markers_at = [&](const Eigen::VectorXd& dofs) {
    deformer.Deform(dofs, &positions);
    Eigen::Matrix3Xd world(3, t.size());
    for (int m = 0; m < t.size(); ++m) {
      world.col(m) = world_from_head * (positions.col(t.markers[m].vertex) * face.face.mm_per_unit);
    }
    return world;
  };
  const Eigen::Matrix3Xd at_neutral = markers_at(neutral), at_sad = markers_at(sad);
  ASSERT_GT((at_sad.col(forehead) - at_neutral.col(forehead)).norm(), 3.0) << "the forehead must move";
  std::vector<bool> found(static_cast<size_t>(t.size()), true);
  FrameRecord r;
  int frame = 0;
  auto step = [&](const Eigen::Matrix3Xd& world) { r = pipeline.ProcessMarkers(world, found, frame++ / 30.0); };
  for (int k = 0; k < 40; ++k) step(at_neutral);
  ASSERT_TRUE(r.neutral_ready) << r.status;
  for (int k = 0; k <= 10; ++k) step(markers_at(neutral + (sad - neutral) * (k / 10.0)));
  for (int k = 0; k < 30; ++k) step(at_sad);
  ASSERT_EQ(r.expression.nearest, sadness);
  const Eigen::Vector3d chin_before = r.head_mm.col(chin);
  found[eye] = false;
  for (int k = 0; k < 10; ++k) {
    step(at_sad);
    EXPECT_LT((r.head_mm.col(chin) - chin_before).norm(), 0.2) << "frame " << k << " without the eye corner";
    EXPECT_EQ(r.expression.nearest, sadness) << "frame " << k << " without the eye corner";
  }
  found[eye] = true;
  for (int k = 0; k < 10; ++k) {
    step(at_sad);
    EXPECT_LT((r.head_mm.col(chin) - chin_before).norm(), 0.2) << "frame " << k << " with the eye corner back";
  }
}

TEST(Pipeline, TheFilteredHeadPosePlacesTheMarkersCloserThanEachFramesOwn) {
  // A still neutral face on a head that nods and sways, every marker measured with 0.5 mm of
  // noise. Each frame's own head pose carries the anchors' noise as a rotation, which the lever
  // arm to the chin multiplies; the markers placed by the filtered pose do not.
  const LoadedFace face = LoadFace("default");
  const MarkerTemplate t = TemplateForFace(face.face);
  Eigen::Matrix3Xd positions;
  FaceDeformer(&face.face).Deform(face.face.NeutralDofs(), &positions);
  Eigen::Matrix3Xd in_head(3, t.size());
  for (int m = 0; m < t.size(); ++m) in_head.col(m) = positions.col(t.markers[m].vertex) * face.face.mm_per_unit;
  auto pose_at = [](double time_s) {
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.translation() = Eigen::Vector3d(15.0 * std::sin(1.3 * time_s), 5.0 * std::sin(0.7 * time_s), 950.0);
    p.rotate(Eigen::AngleAxisd(0.15 * std::sin(1.9 * time_s), Eigen::Vector3d::UnitX()));
    p.rotate(Eigen::AngleAxisd(0.2 * std::sin(1.1 * time_s), Eigen::Vector3d::UnitY()));
    return p;
  };
  auto run = [&](bool filter_pose, double* rotation_error_deg) {
    PipelineOptions o;
    o.filter_head_pose = filter_pose;
    Pipeline pipeline(&face, StereoRig::PaperDefault(), ColourPredicate::DefaultBlue(), t, o);
    std::mt19937 rng(7);
    std::normal_distribution<double> noise(0.0, 0.5);
    const std::vector<bool> found(static_cast<size_t>(t.size()), true);
    double se = 0.0;
    long count = 0;
    std::vector<std::pair<Eigen::Isometry3d, Eigen::Isometry3d>> poses;  // solved, true
    for (int frame = 0; frame < 300; ++frame) {
      const double time_s = frame / 30.0;
      const Eigen::Matrix3Xd truth = pose_at(time_s) * in_head;
      Eigen::Matrix3Xd measured = truth;
      for (Eigen::Index k = 0; k < measured.size(); ++k) measured.data()[k] += noise(rng);
      const FrameRecord r = pipeline.ProcessMarkers(measured, found, time_s);
      if (!r.neutral_ready) continue;
      // The world markers are the head-frame ones placed by the recorded pose.
      EXPECT_LT((r.head_from_world.inverse() * r.head_mm - r.world_mm).cwiseAbs().maxCoeff(), 1e-9);
      if (frame < 60) continue;
      se += (r.world_mm - truth).colwise().squaredNorm().sum();
      count += t.size();
      poses.emplace_back(r.head_from_world.inverse(), pose_at(time_s));
    }
    double position_mm = -1.0;
    HeadPoseError(poses, rotation_error_deg, &position_mm);
    return std::sqrt(se / static_cast<double>(count));
  };
  double filtered_deg = 0.0, own_deg = 0.0;
  const double filtered = run(true, &filtered_deg), own = run(false, &own_deg);
  EXPECT_LT(filtered, 0.8 * own) << "filtered pose " << filtered << " mm, each frame's own " << own << " mm";
  EXPECT_LT(filtered_deg, 0.8 * own_deg) << filtered_deg << "° against " << own_deg << "°";
}

}  // namespace
}  // namespace facecap
