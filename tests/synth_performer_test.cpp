// The synthetic performer (synth/performer.h): determinism, yield points, cycled background
// noise, ground-truth consistency, occlusion flags, the reference rasteriser, appearance changes,
// distractors and bad input; and a performer whose face is not the solver's
// (synth/performer_variation.h): drawn deterministically, saved and read back, its face other than
// the solver's while its truth keeps the intended DOFs; processed by the camera pipeline with and
// without the performer fitted from the session.
#include "synth/performer_variation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "muscle/eyes.h"
#include "pipeline/offline.h"
#include "synth/head_motion.h"
#include "synth/performer.h"
#include "synth/stereo_rig.h"
#include "synth/synth_session.h"
#include "synth_test_util.h"
#include "test_faces.h"
#include "util/error.h"

namespace facecap {
namespace {

using synth_test::DefaultFace;

constexpr double kGeomTol = 1e-9;
constexpr double kPixelTol = 1e-6;

SynthOptions NoisyOptions(std::uint64_t seed) {
  SynthOptions o;
  o.noise_sigma = 2.0;
  o.seed = seed;
  o.blue_distractors = 2;
  return o;
}

TEST(SynthPerformer, SameSeedSameBytesDifferentSeedDifferentNoise) {
  const LoadedFace& face = DefaultFace();
  const Script script = PerformanceByName(face, "happiness");
  SyntheticPerformer a(&face.face, script, NoisyOptions(11));
  SyntheticPerformer b(&face.face, script, NoisyOptions(11));
  SyntheticPerformer c(&face.face, script, NoisyOptions(12));
  SynthFrame fa, fb, fc, fa_again;
  a.Render(40, &fa);
  b.Render(3, &fb);  // a different history must not matter
  b.Render(40, &fb);
  c.Render(40, &fc);
  a.Render(40, &fa_again);
  EXPECT_EQ(fa.stereo.left.image.data, fb.stereo.left.image.data);
  EXPECT_EQ(fa.stereo.right.image.data, fb.stereo.right.image.data);
  EXPECT_EQ(fa.stereo.left.image.data, fa_again.stereo.left.image.data);
  EXPECT_NE(fa.stereo.left.image.data, fc.stereo.left.image.data);
  // Different noise, same scene: the noise-free geometry (truth) agrees only where the seed does
  // not enter, i.e. not the head motion — so compare the noise statistics instead.
  SynthOptions quiet = NoisyOptions(11);
  quiet.noise_sigma = 0.0;
  SyntheticPerformer q(&face.face, script, quiet);
  SynthFrame fq;
  q.Render(40, &fq);
  double sum = 0.0, sum2 = 0.0;
  const auto& noisy = fa.bgr[0].data;
  const auto& clean = fq.bgr[0].data;
  int n = 0;
  for (size_t i = 0; i < clean.size(); ++i) {
    if (clean[i] < 10 || clean[i] > 245) continue;  // not clipped
    const double d = static_cast<double>(noisy[i]) - clean[i];
    sum += d;
    sum2 += d * d;
    ++n;
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.05);
  EXPECT_NEAR(sd, std::sqrt(2.0 * 2.0 + 1.0 / 12.0), 0.1);  // σ and the rounding
  EXPECT_EQ(fa.stereo.left.timestamp_ns, std::llround(40 * 1e9 / 30.0));
  EXPECT_EQ(fa.stereo.sequence, 40u);
  EXPECT_EQ(fa.stereo.skew_ns(), 0);
}

TEST(SynthPerformer, YieldPointsAreCalledThroughoutAndChangeNoPixel) {
  // The live demo yields the CPU between chunks of rendering (RenderOptions::yield_point).
  const LoadedFace& face = DefaultFace();
  const Script script = PerformanceByName(face, "happiness");
  SynthOptions options = NoisyOptions(11);
  options.background_noise_frames = 16;
  options.keep_bgr = false;
  SyntheticPerformer plain(&face.face, script, options);
  int calls = 0;
  options.render.yield_point = [&calls] { ++calls; };
  SyntheticPerformer yielding(&face.face, script, options);
  SynthFrame expected, got;
  for (std::int64_t frame : {0, 40}) {
    calls = 0;
    plain.Render(frame, &expected);
    yielding.Render(frame, &got);
    EXPECT_EQ(got.stereo.left.image.data, expected.stereo.left.image.data) << "frame " << frame;
    EXPECT_EQ(got.stereo.right.image.data, expected.stereo.right.image.data) << "frame " << frame;
    // Truth too: the stickers' image positions and visibility.
    ASSERT_EQ(got.truth.markers.size(), expected.truth.markers.size());
    for (size_t k = 0; k < got.truth.markers.size(); ++k) {
      for (int v = 0; v < 2; ++v) {
        EXPECT_EQ(got.truth.markers[k].views[v].uv, expected.truth.markers[k].views[v].uv);
        EXPECT_EQ(got.truth.markers[k].views[v].state, expected.truth.markers[k].views[v].state);
      }
    }
    // Per view: one every kTrianglesPerYield triangles of each mesh (skin and eyes), one before
    // each sticker but the first, one before and one after the view.
    int per_view = static_cast<int>(face.face.triangles.size()) / RenderOptions::kTrianglesPerYield;
    for (const EyeSpec& eye : face.face.rig.eyes) {
      per_view += static_cast<int>(MakeEyeMesh(eye).triangles.size()) / RenderOptions::kTrianglesPerYield;
    }
    per_view += static_cast<int>(face.face.rig.markers.size()) - 1 + 2;
    EXPECT_EQ(calls, 2 * per_view) << "frame " << frame;
  }
}

TEST(SynthPerformer, CycledBackgroundNoiseRendersTheSameFace) {
  // The live demo's mode: the wall's noise is drawn once for 16 frames and cycled, and only the
  // pixels the foreground drew get fresh noise. Without noise it must give the full render's
  // bytes exactly, in any order of frames (the face, the stickers and a hand crossing the view
  // move the drawn region every frame); with noise, the same statistics.
  const LoadedFace& face = DefaultFace();
  const Script script = PerformanceByName(face, "surprise");
  SynthOptions full = NoisyOptions(5);
  full.hand.enabled = true;
  full.hand.start_s = 0.5;
  full.hand.duration_s = 1.0;
  full.keep_bgr = false;
  SynthOptions cycled = full;
  cycled.background_noise_frames = 16;
  for (double sigma : {0.0, 2.0}) {
    full.noise_sigma = cycled.noise_sigma = sigma;
    SyntheticPerformer a(&face.face, script, full);
    SyntheticPerformer b(&face.face, script, cycled);
    SynthOptions clean_options = full;
    clean_options.noise_sigma = 0.0;
    SyntheticPerformer clean(&face.face, script, clean_options);
    SynthFrame fa, fb, fc, fb16;
    double sum_full = 0.0, sum2_full = 0.0, sum_cycled = 0.0, sum2_cycled = 0.0;
    long n = 0;
    for (std::int64_t f : {0, 20, 21, 35, 3, 44, 60}) {
      a.Render(f, &fa);
      b.Render(f, &fb);
      EXPECT_TRUE(fb.bgr[0].empty());
      if (sigma == 0.0) {
        EXPECT_EQ(fa.stereo.left.image.data, fb.stereo.left.image.data) << "frame " << f;
        EXPECT_EQ(fa.stereo.right.image.data, fb.stereo.right.image.data) << "frame " << f;
        continue;
      }
      clean.Render(f, &fc);
      for (size_t i = 0; i < fc.stereo.left.image.data.size(); i += 2) {  // luma bytes
        const int c = fc.stereo.left.image.data[i];
        if (c < 20 || c > 235) continue;
        const double da = static_cast<double>(fa.stereo.left.image.data[i]) - c;
        const double db = static_cast<double>(fb.stereo.left.image.data[i]) - c;
        sum_full += da;
        sum2_full += da * da;
        sum_cycled += db;
        sum2_cycled += db * db;
        ++n;
      }
    }
    if (sigma == 0.0) continue;
    const double sd_full = std::sqrt(sum2_full / n - std::pow(sum_full / n, 2));
    const double sd_cycled = std::sqrt(sum2_cycled / n - std::pow(sum_cycled / n, 2));
    EXPECT_NEAR(sum_cycled / n, sum_full / n, 0.05);
    EXPECT_NEAR(sd_cycled, sd_full, 0.05 * sd_full);
    EXPECT_GT(sd_cycled, 1.0);
    // The wall's noise repeats after 16 frames (the top-left corner is wall), the face's does not.
    b.Render(10, &fb);
    b.Render(26, &fb16);
    b.Render(11, &fc);
    const Image& i10 = fb.stereo.left.image;
    auto corner_equal = [&](const Image& other) {
      for (int y = 0; y < 40; ++y) {
        if (!std::equal(i10.row(y), i10.row(y) + 160, other.row(y))) return false;
      }
      return true;
    };
    EXPECT_TRUE(corner_equal(fb16.stereo.left.image));
    EXPECT_FALSE(corner_equal(fc.stereo.left.image));
    EXPECT_NE(i10.data, fb16.stereo.left.image.data) << "the face region has fresh noise";
  }
  cycled.keep_bgr = true;
  EXPECT_THROW(SyntheticPerformer(&face.face, script, cycled), InputError);
}

TEST(SynthPerformer, GroundTruthIsConsistent) {
  const LoadedFace& face = DefaultFace();
  SyntheticPerformer p(&face.face, PerformanceByName(face, "all"), SynthOptions{});
  SynthFrame frame;
  for (std::int64_t f : {0, 50, 100, 200}) {
    p.Render(f, &frame);
    const FrameTruth& t = frame.truth;
    EXPECT_NEAR(t.time_s, f / 30.0, 1e-12);
    EXPECT_NEAR(t.world_from_head.linear().determinant(), 1.0, 1e-12);
    EXPECT_TRUE(t.world_from_head.isApprox(p.WorldFromHeadAt(t.time_s)));
    EXPECT_TRUE(t.dofs.isApprox(p.DofsAt(t.time_s)));
    ASSERT_EQ(t.markers.size(), face.face.rig.markers.size());
    for (const MarkerTruth& m : t.markers) {
      EXPECT_LT((t.world_from_head * m.point_in_head - m.point_in_world).norm(), kGeomTol);
      for (int v = 0; v < 2; ++v) {
        const PinholeCamera& cam = v == 0 ? p.rig().left : p.rig().right;
        EXPECT_LT((cam.ProjectFromWorld(m.point_in_world) - m.views[v].uv).norm(), kPixelTol);
        EXPECT_LT((m.views[v].uv_disc - m.views[v].uv).norm(), 0.02);  // perspective bias
        // Every sticker is seen whole by both cameras (the default rig's anchors include the
        // nasion rather than a philtrum sticker the nose hides from the upper camera).
        EXPECT_EQ(m.views[v].state, StickerVisibility::kVisible)
            << m.name << " frame " << f << " view " << v << " fraction " << m.views[v].visible_fraction;
      }
    }
  }
  // The face sits 1 m in front of the rig's midpoint, upright: model y up is image up.
  const Eigen::Isometry3d base = p.WorldFromHeadAt(0.0);
  const Eigen::Vector3d up = base.linear() * Eigen::Vector3d::UnitY();
  EXPECT_LT(up.y(), -0.9);
  const Eigen::Vector3d toward_viewer = base.linear() * Eigen::Vector3d::UnitZ();
  EXPECT_LT(toward_viewer.z(), -0.9);
}

TEST(SynthPerformer, HeadFrameIsModelTimesMmPerUnit) {
  const LoadedFace& face = DefaultFace();
  SynthOptions o;
  o.head_motion.enabled = false;
  SyntheticPerformer p(&face.face, PerformanceByName(face, "neutral"), o);
  SynthFrame frame;
  p.Render(0, &frame);
  for (const MarkerTruth& m : frame.truth.markers) {
    EXPECT_LT((m.point_in_head - face.face.mm_per_unit * face.face.neutral.col(m.vertex)).norm(), kGeomTol);
  }
  // The markers' centroid is 1000 mm in front of the rig's midpoint.
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const MarkerTruth& m : frame.truth.markers) centroid += m.point_in_world;
  centroid /= static_cast<double>(frame.truth.markers.size());
  EXPECT_LT((centroid - Eigen::Vector3d(0, 75, 1000)).norm(), 1e-6);
}

TEST(SynthPerformer, HandOccludesMarkersAndIsFlagged) {
  const LoadedFace& face = DefaultFace();
  SynthOptions o;
  o.hand.enabled = true;
  o.hand.start_s = 1.0;
  o.hand.duration_s = 1.0;
  SyntheticPerformer p(&face.face, PerformanceByName(face, "neutral"), o);
  SynthOptions no_hand = o;
  no_hand.hand.enabled = false;
  SyntheticPerformer bare(&face.face, PerformanceByName(face, "neutral"), no_hand);
  SynthFrame frame, bare_frame;
  p.Render(15, &frame);  // before the hand: as without it
  bare.Render(15, &bare_frame);
  EXPECT_FALSE(frame.truth.hand_active);
  EXPECT_EQ(frame.stereo.left.image.data, bare_frame.stereo.left.image.data);
  p.Render(45, &frame);  // the hand is in front of the face
  bare.Render(45, &bare_frame);
  EXPECT_TRUE(frame.truth.hand_active);
  int hidden = 0;
  for (size_t k = 0; k < frame.truth.markers.size(); ++k) {
    const MarkerTruth& m = frame.truth.markers[k];
    for (int v = 0; v < 2; ++v) {
      if (m.views[v].state == StickerVisibility::kHidden &&
          bare_frame.truth.markers[k].views[v].state == StickerVisibility::kVisible) {
        ++hidden;
        EXPECT_LT(m.views[v].visible_fraction, 0.01);
        // …and there is no blue where it would be.
        const Image& bgr = frame.bgr[v];
        const int x = static_cast<int>(std::floor(m.views[v].uv.x()));  // the pixel it lies on
        const int y = static_cast<int>(std::floor(m.views[v].uv.y()));
        const std::uint8_t* px = bgr.row(y) + 3 * x;
        EXPECT_LT(static_cast<int>(px[0]) - px[2], 0) << m.name;
      }
    }
  }
  EXPECT_GE(hidden, 6);
  // A partly covered sticker at the hand's edge is flagged partial somewhere in the pass.
  int partial = 0;
  for (std::int64_t f = 30; f <= 60; ++f) {
    p.Render(f, &frame);
    for (const MarkerTruth& m : frame.truth.markers) {
      partial += m.views[0].state == StickerVisibility::kPartial;
    }
  }
  EXPECT_GT(partial, 0);
}

TEST(SynthPerformer, ReferenceRasteriserAgrees) {
  const LoadedFace& face = DefaultFace();
  SynthOptions fast;
  SynthOptions ref = fast;
  ref.render.mode = RasterMode::kReference;
  SyntheticPerformer a(&face.face, PerformanceByName(face, "surprise"), fast);
  SyntheticPerformer b(&face.face, PerformanceByName(face, "surprise"), ref);
  SynthFrame fa, fb;
  a.Render(60, &fa);
  b.Render(60, &fb);
  for (int v = 0; v < 2; ++v) {
    int differ = 0;
    const int n = fa.bgr[v].width * fa.bgr[v].height;
    for (int i = 0; i < n; ++i) {
      for (int c = 0; c < 3; ++c) {
        if (std::abs(fa.bgr[v].data[3 * i + c] - fb.bgr[v].data[3 * i + c]) > 2) {
          ++differ;
          break;
        }
      }
    }
    EXPECT_LT(differ, n / 1000) << "view " << v;
  }
}

TEST(SynthPerformer, AppearanceChangesMidSequence) {
  const LoadedFace& face = DefaultFace();
  SynthOptions o;
  o.head_motion.enabled = false;
  o.appearance_change_s = 1.0;
  o.appearance_after.skin_tone = 0.6;
  o.appearance_after.lighting.diffuse = 0.4;
  SyntheticPerformer p(&face.face, PerformanceByName(face, "neutral"), o);
  SynthFrame before, after;
  p.Render(10, &before);
  p.Render(40, &after);
  auto brightness = [](const SynthFrame& f, const Eigen::Vector2d& at) {
    const std::uint8_t* px = f.bgr[0].row(static_cast<int>(at.y())) + 3 * static_cast<int>(at.x());
    return px[0] + px[1] + px[2];
  };
  // A skin pixel between the forehead and the brow markers.
  const Eigen::Vector2d skin = 0.5 * (before.truth.markers[0].views[0].uv + before.truth.markers[4].views[0].uv);
  EXPECT_LT(brightness(after, skin), 0.7 * brightness(before, skin));
}

TEST(SynthPerformer, DistractorsAreBlueAndOnTheWall) {
  const LoadedFace& face = DefaultFace();
  SynthOptions o = NoisyOptions(5);
  o.noise_sigma = 0.0;
  o.blue_distractors = 4;
  SyntheticPerformer p(&face.face, PerformanceByName(face, "neutral"), o);
  ASSERT_EQ(p.distractors().size(), 4u);
  SynthFrame frame;
  p.Render(0, &frame);
  for (const WallDisc& d : p.distractors()) {
    const Eigen::Vector2d uv =
        p.rig().left.ProjectFromWorld(Eigen::Vector3d(d.centre.x(), d.centre.y(), o.wall.distance_mm));
    if (!p.rig().left.InImage(uv)) continue;
    const std::uint8_t* px =
        frame.bgr[0].row(static_cast<int>(std::lround(uv.y()))) + 3 * static_cast<int>(std::lround(uv.x()));
    EXPECT_GT(static_cast<int>(px[0]) - px[2], 100);
  }
}

TEST(SynthPerformer, RejectsBadInput) {
  const LoadedFace& face = DefaultFace();
  SynthOptions o;
  o.fps = 0.0;
  EXPECT_THROW(SyntheticPerformer(&face.face, PerformanceByName(face, "neutral"), o), InputError);
  EXPECT_THROW(PerformanceByName(face, "no_such_expression"), InputError);
  Script s;
  s.dof_names = {"no_such_dof"};
  s.AddKey(0.0, Eigen::VectorXd::Zero(1));
  EXPECT_THROW(SyntheticPerformer(&face.face, s, SynthOptions{}), InputError);
}

TEST(SynthPerformer, PerformanceByNameCoversPresetsAndAll) {
  const LoadedFace& face = DefaultFace();
  const Script one = PerformanceByName(face, "happiness");
  EXPECT_NEAR(one.Duration(), 4.0, 1e-12);  // neutral 1 s, ramp 1 s, hold 1 s, back 1 s
  const Script all = PerformanceByName(face, "all");
  EXPECT_NEAR(all.Duration(), 1.0 + 6 * 3.0, 1e-12);
}

TEST(SynthPerformer, RandomIsDeterministicAndRoundTrips) {
  const LoadedFace face = LoadFace("default");
  const PerformerVariation a = PerformerVariation::Random(face.face, 3), b = PerformerVariation::Random(face.face, 3);
  const PerformerVariation c = PerformerVariation::Random(face.face, 4);
  EXPECT_EQ(a.ToJson(), b.ToJson());
  EXPECT_NE(a.ToJson(), c.ToJson());
  ASSERT_EQ(a.muscles.size(), face.face.rig.muscles.size());
  for (const auto& m : a.muscles) {
    EXPECT_GE(m.strength, 0.5);
    EXPECT_LE(m.strength, 1.5);
    EXPECT_GE(m.offset_mm.norm(), 1.0 - 1e-9);
    EXPECT_LE(m.offset_mm.norm(), 4.0 + 1e-9);
  }
  const auto path = TestTempDir() / "synth_performer.json";
  a.Save(path);
  EXPECT_EQ(PerformerVariation::Load(path).ToJson(), a.ToJson());
  EXPECT_THROW(
      PerformerVariation::FromJson(R"({"format": "facecap.synth_performer", "version": 1, "scale": [3, 1, 1]})", "x"),
      InputError);
  PerformerVariation unknown = a;
  unknown.muscles[0].name = "no_such_muscle";
  EXPECT_THROW(unknown.Apply(face.face), InputError);
}

TEST(SynthPerformer, ItsFaceIsNotTheSolversAndItsSkinMovesWithTheExpression) {
  const LoadedFace face = LoadFace("default");
  const PerformerVariation v = PerformerVariation::Random(face.face, 5);
  const FaceModel own = v.Apply(face.face);
  // Other proportions: the neutral markers sit millimetres from the solver's.
  double worst = 0.0;
  for (const MarkerSpec& m : face.face.rig.markers) {
    worst =
        std::max(worst, (own.neutral.col(m.vertex) - face.face.neutral.col(m.vertex)).norm() * face.face.mm_per_unit);
  }
  EXPECT_GT(worst, 1.0);
  // The strengths scale the intended DOFs; the skin bumps are still at rest and move at an apex.
  const int zyg = face.face.DofIndex("zygomatic_major_L");
  Eigen::VectorXd dofs = face.face.NeutralDofs();
  Eigen::Matrix3Xd rest = own.neutral;
  v.AddSkinMotion(own, dofs, &rest);
  EXPECT_EQ((rest - own.neutral).cwiseAbs().maxCoeff(), 0.0);
  for (const std::string& name : face.face.DofNames()) {
    const int k = face.face.DofIndex(name);
    if (k <= face.face.JawDof()) dofs[k] = 0.5 * face.face.Dofs()[k].max;
  }
  EXPECT_NEAR(v.DrivenDofs(face.face, dofs)[zyg], dofs[zyg] * v.muscles[zyg].strength, 1e-12);
  Eigen::Matrix3Xd moved = own.neutral;
  v.AddSkinMotion(own, dofs, &moved);
  const double most = (moved - own.neutral).colwise().norm().maxCoeff() * face.face.mm_per_unit;
  EXPECT_GT(most, 0.2);
  EXPECT_LT(most, 6.0);
}

// A 5-s smile of a random performer with noise and head motion, processed by the default face.
TEST(SynthPerformer, TheCameraPipelineSolvesAFaceItDidNotMake) {
  const auto tmp = TestTempDir();
  const LoadedFace face = LoadFace("default");
  SynthOptions o;
  o.noise_sigma = 2.0;
  o.head_motion.enabled = true;
  o.seed = 2;
  o.performer = std::make_shared<const PerformerVariation>(PerformerVariation::Random(face.face, 2));
  SyntheticPerformer performer(&face.face, PerformanceByName(face, "happiness"), o);
  SynthSessionOptions so;
  so.frames = 150;
  so.face_spec = "default";
  so.performance_name = "happiness";
  WriteSynthSession(performer, so, tmp / "session");

  ProcessOptions plain_options;
  plain_options.calibrate = false;
  const ProcessSummary plain = ProcessSession(tmp / "session", tmp / "plain", plain_options);
  const ProcessSummary fitted = ProcessSession(tmp / "session", tmp / "fitted", ProcessOptions{});
  ASSERT_TRUE(plain.has_truth);
  EXPECT_GE(plain.tracked_fraction, 0.995);
  EXPECT_EQ(plain.expression_accuracy, 1.0) << "the smile's apex is a smile";
  EXPECT_LE(plain.solved_marker_rmse_mm, 1.5);
  EXPECT_EQ(plain.performer["from"], "none");
  // The strong zygomatic of this performer drives the face's against its bound; fitted from the
  // session, the performer's gain takes it off.
  EXPECT_GT(plain.pinned.fraction, 0.1);
  EXPECT_EQ(fitted.performer["from"], "fitted from the session");
  EXPECT_LT(fitted.pinned.fraction, 0.5 * plain.pinned.fraction);
  EXPECT_LE(fitted.solved_marker_rmse_mm, 1.5);
  EXPECT_TRUE(std::filesystem::exists(tmp / "fitted" / "performer.json"));
}

}  // namespace
}  // namespace facecap
