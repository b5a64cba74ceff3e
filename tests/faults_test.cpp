// Faults through the processing pipeline (docs/robustness.md): rig files from another rig or
// face, a corrupt frame in a recorded session, and a hand passing over the face (markers must
// never swap labels: each tracked marker stays on its own sticker, or is flagged lost).
// The capture-side faults (a camera unplugged mid-capture, a full disk, a killed recorder,
// damaged records) are in capture_worker_test.cpp and session_recovery_test.cpp.
#include <gtest/gtest.h>

#include <fstream>
#include <limits>

#include "capture/session_reader.h"
#include "capture/session_record.h"
#include "pipeline/offline.h"
#include "synth/performer.h"
#include "synth/synth_session.h"
#include "test_faces.h"
#include "util/error.h"

namespace facecap {
namespace {

std::string MessageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Faults, TemplateFromAnotherFaceWithTheSameMarkerNamesIsRefused) {
  // GeoFace's 13 markers are the default head's but for one anchor (below_nose, the paper's,
  // where the default head has nasion); renamed to match and with its face name cleared (as a
  // hand-edited or older template might be), only the vertices tell the faces apart.
  const LoadedFace geo = LoadTestFace("geoface");
  const LoadedFace face = LoadFace("default");
  MarkerTemplate t = TemplateForFace(geo.face);
  t.face.clear();
  for (TemplateMarker& m : t.markers) {
    if (m.name == "below_nose") m.name = "nasion";
  }
  const std::string message =
      MessageOf([&] { Pipeline(&face, StereoRig::PaperDefault(), ColourPredicate::DefaultBlue(), t); });
  EXPECT_NE(message.find("binds 'forehead' to vertex " + std::to_string(geo.face.rig.markers[0].vertex)),
            std::string::npos)
      << message;
  EXPECT_NE(message.find("made for another face"), std::string::npos) << message;
  // A marker bound to a vertex the face does not have.
  MarkerTemplate own = TemplateForFace(face.face);
  own.markers[5].vertex = face.face.VertexCount() + 1000;
  const std::string beyond =
      MessageOf([&] { Pipeline(&face, StereoRig::PaperDefault(), ColourPredicate::DefaultBlue(), own); });
  EXPECT_NE(beyond.find("'" + own.markers[5].name + "' to vertex " + std::to_string(own.markers[5].vertex)),
            std::string::npos)
      << beyond;
  // The face's own template is accepted.
  EXPECT_NO_THROW(
      Pipeline(&face, StereoRig::PaperDefault(), ColourPredicate::DefaultBlue(), TemplateForFace(face.face)));
}

SynthOptions QuietOptions() {
  SynthOptions o;
  o.head_motion.enabled = false;
  o.seed = 5;
  return o;
}

TEST(Faults, FramesOfAnotherSizeThanTheCalibrationAreRefused) {
  // Live capture has no session metadata to compare with: the pipeline checks each frame.
  const LoadedFace face = LoadFace("default");
  SyntheticPerformer performer(&face.face, PerformanceByName(face, "neutral"), QuietOptions());
  SynthFrame frame;
  performer.Render(0, &frame);
  StereoRig other = CalibrationOf(performer.rig());
  other.left.width = other.right.width = 1280;
  other.left.height = other.right.height = 720;
  Pipeline pipeline(&face, other, ColourPredicate::DefaultBlue(), TemplateForFace(face.face));
  const std::string message = MessageOf([&] { pipeline.Process(frame.stereo); });
  EXPECT_NE(message.find("left camera delivers 640x480 images but the calibration is for 1280x720"), std::string::npos)
      << message;
  EXPECT_NE(message.find("another rig"), std::string::npos) << message;
  // The matching calibration processes the same frame.
  Pipeline good(&face, CalibrationOf(performer.rig()), ColourPredicate::DefaultBlue(), TemplateForFace(face.face));
  EXPECT_NO_THROW(good.Process(frame.stereo));
}

TEST(Faults, CorruptFrameInASessionIsCountedAndTheRestProcessed) {
  const LoadedFace face = LoadFace("default");
  SyntheticPerformer performer(&face.face, PerformanceByName(face, "neutral"), QuietOptions());
  SynthSessionOptions so;
  so.frames = 45;
  so.face_spec = "default";
  const auto tmp = TestTempDir();
  const auto dir = tmp / "session";
  WriteSynthSession(performer, so, dir);
  constexpr std::size_t kDamaged = 20;
  {
    const SessionReader reader(dir);
    ASSERT_EQ(reader.size(), 45U);
    // Flip bytes in the middle of frame 20's left image (its record's CRC no longer matches).
    const auto offset = reader.frames()[kDamaged].offset + SessionRecord::kHeaderBytes + 5000;
    std::fstream f(dir / SessionFiles::kFrames, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(offset));
    const char junk[16] = {'\x55', '\x7f', '\x01', '\x02', '\x55', '\x7f', '\x01', '\x02',
                           '\x55', '\x7f', '\x01', '\x02', '\x55', '\x7f', '\x01', '\x02'};
    f.write(junk, sizeof junk);
  }
  std::string problem;
  EXPECT_FALSE(SessionReader(dir).Read(kDamaged, &problem));
  EXPECT_NE(problem.find("frame " + std::to_string(kDamaged)), std::string::npos) << problem;

  const auto out = tmp / "out";
  const ProcessSummary s = ProcessSession(dir, out, ProcessOptions{});
  EXPECT_EQ(s.corrupt_frames, 1U);
  EXPECT_EQ(s.frames, 44U);
  EXPECT_GT(s.tracked_fraction, 0.9);
  EXPECT_EQ(s.ToJson().at("corrupt_frames").get<int>(), 1);
  // markers.csv: a header and one row per good frame, none for frame 20.
  std::ifstream csv(out / "markers.csv");
  std::string line;
  int rows = 0;
  bool has_damaged = false;
  std::getline(csv, line);
  while (std::getline(csv, line)) {
    ++rows;
    has_damaged = has_damaged || line.rfind(std::to_string(kDamaged) + ",", 0) == 0;
  }
  EXPECT_EQ(rows, 44);
  EXPECT_FALSE(has_damaged);
}

// Runs a performance with a hand crossing the face at `hand_height_mm` (world y offset from the
// face centre, down positive) through the pipeline and checks every tracked marker against the
// truth: it must be nearer its own sticker than any other (no swap) and within 3/4 of the closest
// spacing of two stickers (13 mm on the default head). The bound is not tighter because the
// tracking error of obliquely seen stickers alone reaches ~7 mm with head motion, hand or not
// (docs/accuracy.md, "The self performer: synthetic sessions of the solver's own face").
struct HandRun {
  int frames_checked = 0;
  int marker_frames_lost = 0;
  int hand_frames = 0;
  int swaps = 0;
  double worst_error_mm = 0.0;
  int lost_at_end = 0;
  double min_spacing_mm = std::numeric_limits<double>::infinity();
};

HandRun RunHandPass(const std::string& performance, double hand_height_mm, bool head_motion) {
  const LoadedFace face = LoadFace("default");
  SynthOptions o = QuietOptions();
  o.head_motion.enabled = head_motion;
  o.noise_sigma = 1.0;
  o.hand.enabled = true;
  o.hand.start_s = 1.5;
  o.hand.duration_s = 1.2;
  o.hand.from_mm.y() = o.hand.to_mm.y() = hand_height_mm;
  SyntheticPerformer performer(&face.face, PerformanceByName(face, performance), o);
  Pipeline pipeline(&face, CalibrationOf(performer.rig()), ColourPredicate::DefaultBlue(), TemplateForFace(face.face));
  HandRun run;
  const std::int64_t frames = 120;  // 4 s: neutral, the hand from 1.5 s to 2.7 s, then clear
  SynthFrame frame;
  FrameRecord r;
  for (std::int64_t i = 0; i < frames; ++i) {
    performer.Render(i, &frame);
    r = pipeline.Process(frame.stereo);
    run.hand_frames += frame.truth.hand_active;
    if (i == 0) {
      for (std::size_t a = 0; a < frame.truth.markers.size(); ++a) {
        for (std::size_t b = a + 1; b < frame.truth.markers.size(); ++b) {
          run.min_spacing_mm =
              std::min(run.min_spacing_mm,
                       (frame.truth.markers[a].point_in_world - frame.truth.markers[b].point_in_world).norm());
        }
      }
    }
    const double tolerance_mm = 0.75 * run.min_spacing_mm;
    if (!r.tracking) continue;
    ++run.frames_checked;
    const int n = static_cast<int>(r.lost.size());
    for (int j = 0; j < n; ++j) {
      if (r.lost[j]) {
        ++run.marker_frames_lost;
        continue;
      }
      const Eigen::Vector3d p = r.world_mm.col(j);
      const double own = (p - frame.truth.markers[j].point_in_world).norm();
      run.worst_error_mm = std::max(run.worst_error_mm, own);
      for (int k = 0; k < n; ++k) {
        if (k != j && (p - frame.truth.markers[k].point_in_world).norm() < own) {
          ++run.swaps;
          ADD_FAILURE() << "frame " << i << ": marker " << frame.truth.markers[j].name << " sits on "
                        << frame.truth.markers[k].name << "'s sticker";
        }
      }
      if (own > tolerance_mm) {
        ADD_FAILURE() << "frame " << i << ": marker " << frame.truth.markers[j].name << " is " << own
                      << " mm from its sticker and not flagged lost";
      }
    }
  }
  for (bool l : r.lost) run.lost_at_end += l;
  return run;
}

void ExpectCleanPass(const HandRun& run) {
  EXPECT_GT(run.hand_frames, 20) << "the hand must be in front of the face";
  EXPECT_GT(run.marker_frames_lost, 0) << "the hand must hide markers (else the test proves nothing)";
  EXPECT_GT(run.frames_checked, 100);
  EXPECT_EQ(run.swaps, 0);
  EXPECT_EQ(run.lost_at_end, 0) << "every marker is recovered after the hand has passed";
  EXPECT_GT(run.min_spacing_mm, 10.0);
  std::printf(
      "  hand pass: %d frames tracked, %d marker-frames flagged lost, worst error %.2f mm "
      "(stickers >= %.1f mm apart), %d swaps\n",
      run.frames_checked, run.marker_frames_lost, run.worst_error_mm, run.min_spacing_mm, run.swaps);
}

TEST(Faults, HandPassingAtEyeLevelNeverSwapsLabels) {
  ExpectCleanPass(RunHandPass("surprise", -30.0, /*head_motion=*/false));
}

TEST(Faults, HandPassingAtMouthLevelDuringASmileNeverSwapsLabels) {
  ExpectCleanPass(RunHandPass("happiness", 45.0, /*head_motion=*/true));
}

}  // namespace
}  // namespace facecap
