// The synthetic performer's parts: colour conversion, the stereo rig, head motion, determinism,
// ground-truth consistency, occlusion flags, the reference rasteriser and the session folder.
#include <gtest/gtest.h>

#include <fstream>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "capture/session_reader.h"
#include "capture/yuv.h"
#include "muscle/eyes.h"
#include "synth/head_motion.h"
#include "synth/performer.h"
#include "synth/stereo_rig.h"
#include "synth/synth_session.h"
#include "synth_test_util.h"
#include "tracking/stereo_rig.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/json_util.h"

namespace facecap {
namespace {

using synth_test::DefaultFace;

constexpr double kGeomTol = 1e-9;
constexpr double kPixelTol = 1e-6;

// --- colour conversion -------------------------------------------------------------------------

TEST(SynthYuv, StickerBlueIsClearlyBlue) {
  const YuvColour blue = RgbToYuv(30, 60, 200);
  EXPECT_NEAR(blue.y, 73.5, 0.5);
  EXPECT_GT(blue.u, 185.0);
  EXPECT_LT(blue.v, 110.0);
  Image bgr(4, 2, PixelFormat::kBgr), yuyv;
  for (size_t i = 0; i < bgr.data.size(); i += 3) {
    bgr.data[i] = 200;
    bgr.data[i + 1] = 60;
    bgr.data[i + 2] = 30;
  }
  BgrToYuyv(bgr, &yuyv);
  EXPECT_EQ(yuyv.data[0], std::lround(blue.y));
  EXPECT_EQ(yuyv.data[1], std::lround(blue.u));
  EXPECT_EQ(yuyv.data[3], std::lround(blue.v));
  const YuvColour skin = RgbToYuv(0.87 * 255, 0.69 * 255, 0.58 * 255);
  EXPECT_LT(skin.u, 115.0);
  EXPECT_GT(skin.v, 145.0);
}

TEST(SynthYuv, RangesMapBlackAndWhite) {
  EXPECT_NEAR(RgbToYuv(0, 0, 0).y, 16.0, 1e-12);
  EXPECT_NEAR(RgbToYuv(255, 255, 255).y, 235.0, 1e-12);
  EXPECT_NEAR(RgbToYuv(255, 255, 255).u, 128.0, 1e-12);
  EXPECT_NEAR(RgbToYuv(0, 0, 255).u, 240.0, 1e-9);
  EXPECT_NEAR(RgbToYuv(255, 0, 0).v, 240.0, 1e-9);
  EXPECT_NEAR(RgbToYuv(255, 255, 255, YuvRange::kFull).y, 255.0, 1e-12);
  EXPECT_NEAR(RgbToYuv(0, 0, 255, YuvRange::kFull).u, 255.5, 1e-9);
}

TEST(SynthYuv, RoundTripOfPairsOfEqualColour) {
  for (YuvRange range : {YuvRange::kStudio, YuvRange::kFull}) {
    Image bgr(64, 4, PixelFormat::kBgr);
    for (int y = 0; y < 4; ++y) {
      for (int x = 0; x < 64; ++x) {
        std::uint8_t* p = bgr.row(y) + 3 * x;
        const int pair = x / 2;
        p[0] = static_cast<std::uint8_t>(20 + 7 * pair);
        p[1] = static_cast<std::uint8_t>(200 - 5 * pair + 10 * y);
        p[2] = static_cast<std::uint8_t>(40 + 3 * pair);
      }
    }
    Image yuyv, back;
    BgrToYuyv(bgr, &yuyv, range);
    EXPECT_EQ(yuyv.format, PixelFormat::kYuyv);
    YuyvToBgr(yuyv, &back, range);
    for (size_t i = 0; i < bgr.data.size(); ++i) {
      ASSERT_NEAR(bgr.data[i], back.data[i], 2) << "byte " << i;
    }
  }
}

TEST(SynthYuv, RejectsWrongFormats) {
  Image grey(4, 4, PixelFormat::kGrey), out;
  EXPECT_THROW(BgrToYuyv(grey, &out), InputError);
  EXPECT_THROW(YuyvToBgr(grey, &out), InputError);
}

// --- rig -----------------------------------------------------------------------------------------

TEST(SynthRig, PaperDefaultIsVertical150mm) {
  const VirtualStereoRig rig = MakeStereoRig();
  EXPECT_NEAR(rig.Baseline(), 150.0, kGeomTol);
  EXPECT_TRUE(rig.left.cam_from_world.isApprox(Eigen::Isometry3d::Identity()));
  // The right camera is below the left (world y down).
  EXPECT_NEAR(rig.right.CentreInWorld().y(), 150.0, kGeomTol);
  EXPECT_EQ(rig.left.width, 640);
  EXPECT_EQ(rig.left.height, 480);
  EXPECT_DOUBLE_EQ(rig.left.fx, 770.0);
}

TEST(SynthRig, ProjectionMatchesMatrixAndOpenCv) {
  StereoRigOptions o;
  o.vertical = false;
  o.converge_mm = 1000.0;
  for (const VirtualStereoRig& rig : {MakeStereoRig(), MakeStereoRig(o)}) {
    for (const PinholeCamera* cam : {&rig.left, &rig.right}) {
      const Eigen::Matrix<double, 3, 4> p = cam->ProjectionMatrix();
      const std::vector<cv::Point3d> points = {{10, -20, 900}, {-60, 90, 1100}, {0, 75, 1000}};
      cv::Mat rvec, k(3, 3, CV_64F), dist = cv::Mat::zeros(5, 1, CV_64F);
      cv::Mat rmat(3, 3, CV_64F), tvec(3, 1, CV_64F);
      for (int r = 0; r < 3; ++r) {
        tvec.at<double>(r) = cam->cam_from_world.translation()[r];
        for (int c = 0; c < 3; ++c) {
          rmat.at<double>(r, c) = cam->cam_from_world.linear()(r, c);
          k.at<double>(r, c) = cam->K()(r, c);
        }
      }
      cv::Rodrigues(rmat, rvec);
      std::vector<cv::Point2d> cv_uv;
      cv::projectPoints(points, rvec, tvec, k, dist, cv_uv);
      for (size_t i = 0; i < points.size(); ++i) {
        const Eigen::Vector3d x(points[i].x, points[i].y, points[i].z);
        const Eigen::Vector2d uv = cam->Project(x);
        const Eigen::Vector3d h = p * x.homogeneous();
        EXPECT_NEAR(uv.x(), h.x() / h.z(), kPixelTol);
        EXPECT_NEAR(uv.y(), h.y() / h.z(), kPixelTol);
        EXPECT_NEAR(uv.x(), cv_uv[i].x, kPixelTol);
        EXPECT_NEAR(uv.y(), cv_uv[i].y, kPixelTol);
      }
    }
    EXPECT_NEAR(rig.Baseline(), 150.0, kGeomTol);
  }
}

TEST(SynthRig, ConvergedCamerasLookAtTheMidline) {
  StereoRigOptions o;
  o.converge_mm = 1000.0;
  const VirtualStereoRig rig = MakeStereoRig(o);
  // The point on the midline at the convergence distance projects near both principal points.
  const Eigen::Vector3d mid = rig.Midpoint();
  const Eigen::Vector3d axis =
      (rig.left.cam_from_world.linear().row(2).transpose() + rig.right.cam_from_world.linear().row(2).transpose())
          .normalized();
  const Eigen::Vector3d target = mid + 1000.0 * axis;
  EXPECT_NEAR((rig.left.Project(target) - Eigen::Vector2d(319.5, 239.5)).norm(), 0.0, 1e-6);
  EXPECT_NEAR((rig.right.Project(target) - Eigen::Vector2d(319.5, 239.5)).norm(), 0.0, 1e-6);
}

TEST(SynthRig, RejectsBadOptions) {
  StereoRigOptions o;
  o.width = 641;
  EXPECT_THROW(MakeStereoRig(o), InputError);
  o = {};
  o.baseline_mm = 0.0;
  EXPECT_THROW(MakeStereoRig(o), InputError);
}

// --- head motion ---------------------------------------------------------------------------------

TEST(SynthHeadMotion, BoundedSmoothAndSeeded) {
  HeadMotionOptions o;
  const HeadMotion a(o, 7), b(o, 7), c(o, 8);
  double max_rot = 0.0, max_tr = 0.0, max_step = 0.0;
  std::array<double, 6> prev = a.ComponentsAt(0.0);
  for (int i = 1; i <= 3000; ++i) {
    const double t = i / 100.0;
    const std::array<double, 6> x = a.ComponentsAt(t);
    for (int k = 0; k < 6; ++k) {
      (k < 3 ? max_rot : max_tr) = std::max(k < 3 ? max_rot : max_tr, std::abs(x[k]));
      max_step = std::max(max_step, std::abs(x[k] - prev[k]) * (k < 3 ? 180.0 / std::numbers::pi : 1.0));
    }
    prev = x;
    EXPECT_TRUE(a.MotionAt(t).isApprox(b.MotionAt(t)));
  }
  EXPECT_LE(max_rot, 10.0 * std::numbers::pi / 180.0 + 1e-12);
  EXPECT_GT(max_rot, 3.0 * std::numbers::pi / 180.0);
  EXPECT_LE(max_tr, 20.0 + 1e-12);
  EXPECT_GT(max_tr, 5.0);
  EXPECT_LT(max_step, 0.6);  // degrees or mm per 10 ms: smooth
  EXPECT_FALSE(a.MotionAt(1.0).isApprox(c.MotionAt(1.0)));
  o.enabled = false;
  EXPECT_TRUE(HeadMotion(o, 7).MotionAt(2.0).isApprox(Eigen::Isometry3d::Identity()));
}

// --- performer -----------------------------------------------------------------------------------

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
        const Eigen::Vector3d h = cam.ProjectionMatrix() * m.point_in_world.homogeneous();
        EXPECT_LT((h.hnormalized() - m.views[v].uv).norm(), kPixelTol);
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
        const int x = static_cast<int>(std::lround(m.views[v].uv.x()));
        const int y = static_cast<int>(std::lround(m.views[v].uv.y()));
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
    const Eigen::Vector2d uv = p.rig().left.Project(Eigen::Vector3d(d.centre.x(), d.centre.y(), o.wall.distance_mm));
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

// --- session folder ------------------------------------------------------------------------------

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
