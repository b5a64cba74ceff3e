// Tracking primitives: colour predicate, blob detection, triangulation, head frame, filters,
// calibration files.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <random>

#include "test_faces.h"
#include "tracking/blob_detector.h"
#include "tracking/colour_predicate.h"
#include "tracking/head_frame.h"
#include "tracking/stereo_rig.h"
#include "tracking/temporal_filter.h"
#include "tracking/triangulation.h"
#include "util/error.h"

namespace facecap {
namespace {

constexpr double kSubPixelTol = 0.05;  // px
constexpr double kPointTol = 1e-6;     // mm

// A YUYV image of a skin-coloured background with anti-aliased blue discs (4×4 supersampling).
Image DrawDiscs(int w, int h, const std::vector<Eigen::Vector3d>& discs /* x, y, radius */) {
  Image img(w, h, PixelFormat::kYuyv);
  const YuvSample skin = BgrToYuv(150, 175, 220), blue = BgrToYuv(200, 60, 30);
  std::vector<double> cover(static_cast<size_t>(w) * h, 0.0);
  for (const Eigen::Vector3d& d : discs) {
    for (int y = std::max(0, int(d.y() - d.z() - 2)); y < std::min(h, int(d.y() + d.z() + 2)); ++y) {
      for (int x = std::max(0, int(d.x() - d.z() - 2)); x < std::min(w, int(d.x() + d.z() + 2)); ++x) {
        int in = 0;
        for (int sy = 0; sy < 4; ++sy) {
          for (int sx = 0; sx < 4; ++sx) {
            const double px = x + (sx + 0.5) / 4.0, py = y + (sy + 0.5) / 4.0;
            in += std::hypot(px - d.x(), py - d.y()) <= d.z();
          }
        }
        cover[static_cast<size_t>(y) * w + x] = std::max(cover[static_cast<size_t>(y) * w + x], in / 16.0);
      }
    }
  }
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; x += 2) {
      const double c0 = cover[static_cast<size_t>(y) * w + x], c1 = cover[static_cast<size_t>(y) * w + x + 1];
      auto mix = [](double a, double b, double t) { return static_cast<std::uint8_t>(std::lround(a + (b - a) * t)); };
      std::uint8_t* m = img.row(y) + x * 2;
      const double c = 0.5 * (c0 + c1);
      m[0] = mix(skin.y, blue.y, c0);
      m[1] = mix(skin.u, blue.u, c);
      m[2] = mix(skin.y, blue.y, c1);
      m[3] = mix(skin.v, blue.v, c);
    }
  }
  return img;
}

TEST(ColourPredicate, DefaultBlueAcceptsStickersNotSkinOrGrey) {
  const ColourPredicate p = ColourPredicate::DefaultBlue();
  const YuvSample blue = BgrToYuv(200, 60, 30), skin = BgrToYuv(150, 175, 220), grey = BgrToYuv(128, 128, 128);
  EXPECT_TRUE(p.Test(blue.y, blue.u, blue.v));
  EXPECT_FALSE(p.Test(skin.y, skin.u, skin.v));
  EXPECT_FALSE(p.Test(grey.y, grey.u, grey.v));
  EXPECT_FALSE(p.Test(5, blue.u, blue.v)) << "too dark: outside the luminance window";
}

// A sticker that compressed chroma has blurred into the skin (measured at Motion-JPEG 75: chroma
// 7 within 25° of blue, beside skin of chroma 18 at 140°) is not blue enough for the default
// predicate but is bluer than the skin; shadowed skin (its chroma scaled down) and grey wall are
// not.
TEST(ColourPredicate, RelativeToTheSkinAcceptsAFadedStickerNotAShadow) {
  const ColourPredicate p = ColourPredicate::DefaultBlue();
  const double blue = std::atan2(-21.0, 127.0);
  EXPECT_NEAR(p.MeanHue(), blue, 0.1) << "within a few degrees (the table ends at the chroma range)";
  EXPECT_TRUE(std::isnan(ColourPredicate().MeanHue())) << "accepting nothing, it has no hue";
  auto at = [&](double chroma, double from_blue_deg) {
    const double a = blue + from_blue_deg * std::numbers::pi / 180.0;
    return std::pair<std::uint8_t, std::uint8_t>(static_cast<std::uint8_t>(std::lround(128 + chroma * std::cos(a))),
                                                 static_cast<std::uint8_t>(std::lround(128 + chroma * std::sin(a))));
  };
  const auto [su, sv] = at(18.0, 140.0);  // skin
  const auto [fu, fv] = at(7.0, 25.0);    // the faded sticker
  const auto [hu, hv] = at(9.0, 140.0);   // the skin in a shadow: half its chroma
  EXPECT_FALSE(p.Test(60, fu, fv)) << "too faint for the default predicate";
  const ColourPredicate relative = p.RelativeTo(su, sv, p.MeanHue(), 12.0, 30.0 * std::numbers::pi / 180.0);
  EXPECT_TRUE(relative.Test(60, fu, fv));
  EXPECT_FALSE(relative.Test(60, hu, hv)) << "a shadow only scales the skin's chroma";
  EXPECT_FALSE(relative.Test(100, su, sv)) << "the skin itself";
  const YuvSample grey = BgrToYuv(194, 204, 199);  // the synthetic wall
  EXPECT_FALSE(relative.Test(grey.y, grey.u, grey.v));
  EXPECT_FALSE(relative.Test(5, fu, fv)) << "the luma window stays";
}

TEST(ColourPredicate, TrainingLearnsAColourAndExcludesNegatives) {
  std::mt19937 rng(1);
  std::normal_distribution<double> n(0.0, 3.0);
  std::vector<YuvSample> pos, neg;
  for (int i = 0; i < 500; ++i) {
    pos.push_back(BgrToYuv(40 + n(rng), 180 + n(rng), 40 + n(rng)));  // green stickers
    neg.push_back(BgrToYuv(150 + n(rng), 175 + n(rng), 220 + n(rng)));
  }
  ColourPredicate p;
  EXPECT_EQ(p.AcceptedCells(), 0);
  p.Train(pos, neg);
  const YuvSample g = BgrToYuv(40, 180, 40), s = BgrToYuv(150, 175, 220);
  EXPECT_TRUE(p.Test(g.y, g.u, g.v));
  EXPECT_FALSE(p.Test(s.y, s.u, s.v));
  EXPECT_THROW(p.Train({}, neg), InputError);
}

TEST(ColourPredicate, SaveLoadRoundTripAndBadFiles) {
  const ColourPredicate p = ColourPredicate::DefaultBlue();
  const auto dir = TestTempDir();
  p.Save(dir / "p.json");
  const ColourPredicate q = ColourPredicate::Load(dir / "p.json");
  EXPECT_EQ(q.AcceptedCells(), p.AcceptedCells());
  EXPECT_EQ(q.y_min(), p.y_min());
  EXPECT_EQ(q.ToJson(), p.ToJson());
  std::ofstream(dir / "bad.json") << R"({"format": "facecap.predicate", "version": 1, "uv_bits": 6,
    "y_min": 10, "y_max": 200, "table": ["01"]})";
  try {
    ColourPredicate::Load(dir / "bad.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("table"), std::string::npos) << e.what();
  }
}

TEST(BlobDetector, FindsEveryDiscWithSubPixelCentroids) {
  const std::vector<Eigen::Vector3d> discs = {
      {100.3, 80.7, 4.1}, {300.55, 200.2, 5.0}, {500.9, 400.45, 3.6}, {320.0, 240.0, 4.5}};
  const Image img = DrawDiscs(640, 480, discs);
  const ColourPredicate p = ColourPredicate::DefaultBlue();
  const BlobDetector detector(&p);
  const std::vector<Blob> blobs = detector.Detect(img);
  ASSERT_EQ(blobs.size(), discs.size());
  for (const Eigen::Vector3d& d : discs) {
    double best = 1e9;
    for (const Blob& b : blobs) best = std::min(best, std::hypot(b.x - d.x(), b.y - d.y()));
    EXPECT_LT(best, kSubPixelTol) << "disc at " << d.transpose();
  }
}

TEST(BlobDetector, RoiModeFindsTheSameBlobsInsideTheRegions) {
  const std::vector<Eigen::Vector3d> discs = {{100.3, 80.7, 4.1}, {300.55, 200.2, 5.0}, {500, 400, 4}};
  const Image img = DrawDiscs(640, 480, discs);
  const ColourPredicate p = ColourPredicate::DefaultBlue();
  const BlobDetector detector(&p);
  const std::vector<Blob> full = detector.Detect(img);
  const std::vector<Blob> roi = detector.Detect(img, {{280, 180, 320, 220}, {80, 60, 120, 100}});
  ASSERT_EQ(roi.size(), 2u);
  for (const Blob& b : roi) {
    bool found = false;
    for (const Blob& f : full) found |= std::hypot(b.x - f.x, b.y - f.y) < 1e-9;
    EXPECT_TRUE(found);
  }
}

TEST(BlobDetector, ChromaBoxHoldsEveryAcceptedColour) {
  // The detector rejects pixels outside the predicate's (U, V) box before the table: the box must
  // hold every colour the table accepts, for the default and for a trained predicate.
  const ColourPredicate blue = ColourPredicate::DefaultBlue();
  ColourPredicate trained;
  std::mt19937 rng(2);
  std::normal_distribution<double> n(0.0, 4.0);
  std::vector<YuvSample> green;
  for (int i = 0; i < 300; ++i) green.push_back(BgrToYuv(40 + n(rng), 190 + n(rng), 60 + n(rng)));
  trained.Train(green, {});
  for (const ColourPredicate* p : {&blue, static_cast<const ColourPredicate*>(&trained)}) {
    const ColourPredicate::ChromaBox box = p->ChromaBounds();
    int accepted = 0;
    for (int u = 0; u < 256; ++u) {
      for (int v = 0; v < 256; ++v) {
        if (!p->TestChroma(static_cast<std::uint8_t>(u), static_cast<std::uint8_t>(v))) continue;
        ++accepted;
        ASSERT_TRUE(u >= box.u_min && u <= box.u_max && v >= box.v_min && v <= box.v_max) << u << "," << v;
      }
    }
    EXPECT_GT(accepted, 0);
  }
  const ColourPredicate::ChromaBox none = ColourPredicate().ChromaBounds();
  EXPECT_GT(none.u_min, none.u_max);
}

TEST(BlobDetector, OddRegionsAndReuseGiveTheSameBlobs) {
  // Regions starting and ending on odd columns (half a YUYV macropixel, and not a multiple of the
  // four macropixels tested at once), and a detector reused after a busier frame, find exactly
  // what a fresh full-frame detection finds.
  const std::vector<Eigen::Vector3d> discs = {{101.3, 80.7, 4.1}, {303.55, 200.2, 5.0}, {501, 401, 4}};
  const Image img = DrawDiscs(640, 480, discs);
  const ColourPredicate p = ColourPredicate::DefaultBlue();
  const std::vector<Blob> fresh = BlobDetector(&p).Detect(img);
  ASSERT_EQ(fresh.size(), discs.size());
  const BlobDetector reused(&p);
  std::vector<Eigen::Vector3d> many;
  for (int i = 0; i < 60; ++i) many.push_back({17.0 + 10.3 * (i % 60), 23.0 + 7.1 * (i % 9), 3.0});
  EXPECT_FALSE(reused.Detect(DrawDiscs(640, 480, many)).empty());
  const std::vector<Blob> again = reused.Detect(img);
  const std::vector<Blob> odd = reused.Detect(img, {{91, 71, 113, 93}, {289, 187, 317, 215}, {487, 389, 515, 413}});
  for (const std::vector<Blob>* found : {&again, &odd}) {
    ASSERT_EQ(found->size(), fresh.size());
    for (const Blob& b : *found) {
      double best = 1e9;
      for (const Blob& f : fresh) best = std::min(best, std::hypot(b.x - f.x, b.y - f.y));
      EXPECT_LT(best, 1e-9);
    }
  }
}

TEST(BlobDetector, DegenerateFrames) {
  const ColourPredicate p = ColourPredicate::DefaultBlue();
  const BlobDetector detector(&p);
  EXPECT_TRUE(detector.Detect(DrawDiscs(64, 48, {})).empty()) << "no markers";
  // A single isolated blue pixel and a huge blue wall are removed by the area limits.
  Image img = DrawDiscs(64, 48, {{10.5, 10.5, 0.5}});
  EXPECT_TRUE(detector.Detect(img).empty());
  EXPECT_TRUE(detector.Detect(DrawDiscs(640, 480, {{320, 240, 200}})).empty());
  // Too many candidates are all returned (the template decides).
  std::vector<Eigen::Vector3d> many;
  for (int i = 0; i < 40; ++i) many.push_back({20.0 + 15 * (i % 20), 20.0 + 30 * (i / 20), 4.0});
  EXPECT_EQ(detector.Detect(DrawDiscs(640, 480, many)).size(), 40u);
  EXPECT_THROW(detector.Detect(Image()), InputError);
}

TEST(BlobDetector, AStickerSeenEdgeOnIsFoundUnlessTheMedianIsOn) {
  // A sticker seen nearly edge-on: its blue core is a line one pixel thick (10 px long, at
  // y = 20). The paper's 3×3 median erases it; the default detector keeps it.
  std::vector<Eigen::Vector3d> line;
  for (int x = 10; x < 20; ++x) line.push_back({x + 0.5, 20.5, 0.55});
  const Image img = DrawDiscs(64, 48, line);
  const ColourPredicate p = ColourPredicate::DefaultBlue();
  const std::vector<Blob> found = BlobDetector(&p).Detect(img);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_NEAR(found[0].x, 15.0, 0.1);
  EXPECT_NEAR(found[0].y, 20.5, 0.1);
  BlobDetectorOptions paper;
  paper.median = true;
  EXPECT_TRUE(BlobDetector(&p, paper).Detect(img).empty());
  EXPECT_TRUE(DetectBlobsOpenCv(img, p, paper).empty());
}

TEST(BlobDetector, AgreesWithTheOpenCvBaseline) {
  const std::vector<Eigen::Vector3d> discs = {{100.3, 80.7, 4.1}, {300.55, 200.2, 5.0}, {500, 400, 4}};
  const Image img = DrawDiscs(640, 480, discs);
  const ColourPredicate p = ColourPredicate::DefaultBlue();
  BlobDetectorOptions binary;
  binary.weighted_centroid = false;
  const std::vector<Blob> ours = BlobDetector(&p, binary).Detect(img);
  const std::vector<Blob> cv = DetectBlobsOpenCv(img, p, binary);
  ASSERT_EQ(ours.size(), cv.size());
  for (const Blob& b : ours) {
    double best = 1e9;
    for (const Blob& c : cv) best = std::min(best, std::hypot(b.x - c.x, b.y - c.y));
    EXPECT_LT(best, 0.25);  // same mask up to border/colour-conversion rounding
  }
}

StereoRig DistortedRig() {
  StereoRig rig = StereoRig::PaperDefault();
  rig.left.distortion << -0.12, 0.05, 0.001, -0.0005, 0.0;
  rig.right.distortion << -0.10, 0.04, -0.0008, 0.0003, 0.0;
  rig.r = Eigen::AngleAxisd(0.03, Eigen::Vector3d(0.2, 1, 0.1).normalized()).toRotationMatrix();
  return rig;
}

TEST(Triangulation, RoundTripThroughProjection) {
  const StereoRig rig = DistortedRig();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-120.0, 120.0);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d x(u(rng), u(rng), 1000.0 + u(rng));
    const TriangulatedPoint t = Triangulate(rig, rig.ProjectLeft(x), rig.ProjectRight(x));
    ASSERT_TRUE(t.valid);
    EXPECT_LT((t.point_in_world - x).norm(), kPointTol);
    EXPECT_LT(t.reprojection_px, 1e-6);
  }
}

TEST(Triangulation, NoiseGivesAResidualAndParallelRaysAreInvalid) {
  const StereoRig rig = StereoRig::PaperDefault();
  const Eigen::Vector3d x(10, 20, 1000);
  const TriangulatedPoint t = Triangulate(rig, rig.ProjectLeft(x) + Eigen::Vector2d(0.5, 0.0),
                                          rig.ProjectRight(x) + Eigen::Vector2d(-0.5, 0.0));
  ASSERT_TRUE(t.valid);
  EXPECT_GT(t.reprojection_px, 0.2);
  // The same pixel in both cameras of a vertical rig: rays parallel → at infinity.
  const TriangulatedPoint p = Triangulate(rig, {320, 240}, {320, 240});
  EXPECT_FALSE(p.valid);
}

TEST(StereoRig, YamlRoundTripAndBadFiles) {
  const StereoRig rig = DistortedRig();
  const auto dir = TestTempDir();
  rig.Save(dir / "calib.yml");
  const StereoRig back = StereoRig::Load(dir / "calib.yml");
  EXPECT_TRUE(back.left.k.isApprox(rig.left.k));
  EXPECT_TRUE(back.right.distortion.isApprox(rig.right.distortion));
  EXPECT_TRUE(back.r.isApprox(rig.r));
  EXPECT_TRUE(back.t.isApprox(rig.t));
  EXPECT_NEAR(back.baseline_mm(), 150.0, 1e-9);
  const Eigen::Vector3d x(5, -30, 950);
  EXPECT_LT(rig.EpipolarDistance(rig.ProjectLeft(x), rig.ProjectRight(x)), 1e-6);
  std::ofstream(dir / "bad.yml") << "%YAML:1.0\nK1: [1, 2]\n";
  EXPECT_THROW(StereoRig::Load(dir / "bad.yml"), InputError);
  std::ofstream(dir / "garbage.yml") << "this is { not yaml";
  EXPECT_THROW(StereoRig::Load(dir / "garbage.yml"), InputError);
  EXPECT_THROW(StereoRig::Load(dir / "missing.yml"), InputError);
}

TEST(HeadFrame, PaperFrameIsARotationAndMatchesTheDefinition) {
  const Eigen::Vector3d a1(0, -60, 950), a2(-45, -20, 960), a3(0, 20, 930), a4(45, -20, 960);
  const Eigen::Isometry3d f = PaperHeadFrame(a1, a2, a3, a4);
  EXPECT_NEAR(f.linear().determinant(), 1.0, 1e-12);
  EXPECT_TRUE((f.linear() * f.linear().transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-12));
  EXPECT_TRUE(f.linear().col(0).isApprox((a2 - a4).normalized()));
  EXPECT_TRUE(f.translation().isApprox(0.25 * (a1 + a2 + a3 + a4)));
}

TEST(HeadFrame, RigidFitRecoversMotionFromAnyThreeAnchors) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Matrix3Xd neutral(3, 4);
  neutral << 0, -45, 0, 45, 60, 20, -20, 20, 10, -5, 15, -5;
  for (int trial = 0; trial < 10; ++trial) {
    Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
    motion.linear() =
        Eigen::AngleAxisd(0.3 * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized()).toRotationMatrix();
    motion.translation() = Eigen::Vector3d(u(rng), u(rng), u(rng)) * 50.0;
    const Eigen::Matrix3Xd current = motion * neutral;
    for (int drop = -1; drop < 4; ++drop) {
      std::vector<bool> use(4, true);
      if (drop >= 0) use[drop] = false;
      const RigidFit fit = FitRigid(current, neutral, use);
      ASSERT_TRUE(fit.valid);
      EXPECT_TRUE(fit.target_from_source.isApprox(motion.inverse(), 1e-9));
      EXPECT_LT(fit.rms, 1e-9);
    }
  }
  // Two anchors, or three collinear ones, do not define a frame.
  EXPECT_FALSE(FitRigid(neutral, neutral, {true, true, false, false}).valid);
  Eigen::Matrix3Xd line(3, 3);
  line << 0, 1, 2, 0, 1, 2, 0, 1, 2;
  EXPECT_FALSE(FitRigid(line, line).valid);
}

TEST(HeadFrame, RobustFitLeavesOutTheOneAnchorAnExpressionMoves) {
  // Four anchors laid out as the paper's (mm): forehead, outer eyes, below the nose.
  Eigen::Matrix3Xd neutral(3, 4);
  neutral << 0, -49, 49, 0, 47, 4.5, 4.5, -45, 86, 67, 67, 82;
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.15);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::Isometry3d world_from_head = Eigen::Isometry3d::Identity();
    world_from_head.linear() =
        Eigen::AngleAxisd(0.3 * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized()).toRotationMatrix();
    world_from_head.translation() = Eigen::Vector3d(20 * u(rng), 20 * u(rng), 1000 + 20 * u(rng));
    Eigen::Matrix3Xd head = neutral;
    for (int i = 0; i < 4; ++i) head.col(i) += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    const int moved = trial % 4;
    head(1, moved) += 7.8;  // the forehead in surprise (the others: other expressions)
    const Eigen::Matrix3Xd world = world_from_head * head;
    const std::vector<bool> use(4, true);
    const RigidFit robust = FitRigidRobust(world, neutral, use, 1.5);
    ASSERT_TRUE(robust.valid);
    EXPECT_EQ(robust.excluded, moved);
    const RigidFit plain = FitRigid(world, neutral, use);
    // The robust frame is right to the noise; the plain one is tilted by the moved anchor.
    const Eigen::Isometry3d truth = world_from_head.inverse();
    const Eigen::Vector3d chin = world_from_head * Eigen::Vector3d(0, -110, 85);
    EXPECT_LT((robust.target_from_source * chin - truth * chin).norm(), 1.0);
    EXPECT_GT((plain.target_from_source * chin - truth * chin).norm(), 1.5);
  }
  // Every anchor where it should be (noise only): all four kept.
  Eigen::Matrix3Xd still = neutral;
  still(0, 1) += 0.3;
  EXPECT_EQ(FitRigidRobust(still, neutral, {true, true, true, true}, 1.5).excluded, -1);
  // Three anchors leave nothing to compare: the plain fit. 0 disables the test.
  Eigen::Matrix3Xd moved = neutral;
  moved(1, 0) += 7.8;
  EXPECT_EQ(FitRigidRobust(moved, neutral, {true, true, true, false}, 1.5).excluded, -1);
  EXPECT_EQ(FitRigidRobust(moved, neutral, {true, true, true, true}, 0.0).excluded, -1);
  // Hysteresis: an anchor off by 1 mm (under the threshold) stays out if it was out last frame.
  Eigen::Matrix3Xd near = neutral;
  near(1, 0) += 1.0;
  EXPECT_EQ(FitRigidRobust(near, neutral, {true, true, true, true}, 1.5).excluded, -1);
  EXPECT_EQ(FitRigidRobust(near, neutral, {true, true, true, true}, 1.5, 0).excluded, 0);
  EXPECT_EQ(FitRigidRobust(neutral, neutral, {true, true, true, true}, 1.5, 0).excluded, -1)
      << "back where it belongs: back in";
  // Two anchors moved: no three agree, so no anchor is singled out.
  moved(1, 3) -= 6.0;
  EXPECT_EQ(FitRigidRobust(moved, neutral, {true, true, true, true}, 1.5).excluded, -1);
}

TEST(TemporalFilter, MovingAverageHalvesVarianceAndOneEuroSmoothsStillMarkers) {
  std::mt19937 rng(8);
  std::normal_distribution<double> n(0.0, 1.0);
  for (FilterKind kind : {FilterKind::kMovingAverage, FilterKind::kOneEuro}) {
    FilterOptions o;
    o.kind = kind;
    MarkerFilter f(1, o);
    double raw = 0.0, filtered = 0.0;
    const int frames = 4000;
    for (int i = 0; i < frames; ++i) {
      Eigen::Matrix3Xd p(3, 1);
      p << n(rng), n(rng), n(rng);
      const Eigen::Matrix3Xd q = f.Filter(p, 1.0 / 60.0);
      if (i > 10) {
        raw += p.squaredNorm();
        filtered += q.squaredNorm();
      }
    }
    EXPECT_LT(filtered / raw, kind == FilterKind::kMovingAverage ? 0.40 : 0.2);
  }
  // A lost sample passes through as NaN and restarts the filter.
  MarkerFilter f(1, FilterOptions{});
  Eigen::Matrix3Xd lost = Eigen::Matrix3Xd::Constant(3, 1, std::nan(""));
  EXPECT_FALSE(f.Filter(lost, 0.016).allFinite());
  Eigen::Matrix3Xd back(3, 1);
  back << 5, 5, 5;
  EXPECT_TRUE(f.Filter(back, 0.016).isApprox(back));
}

// One marker through still → a steady 20 mm/s move along x → still, with white noise of σ
// 0.3 mm per axis, 30 frames a second: the error of the filtered position against the truth,
// RMS over the still stretch after `settle` seconds, and the mean along x over the last half of
// the move (the lag).
struct FilterRun {
  double still_rms = 0.0, raw_still_rms = 0.0, lag = 0.0, after_stop_rms = 0.0, after_stop_max = 0.0;
};
FilterRun RunStillMoveStill(const FilterOptions& options, const Eigen::Vector3d& noise_told) {
  std::mt19937 rng(21);
  std::normal_distribution<double> n(0.0, 0.3);
  MarkerFilter f(1, options);
  f.SetMeasurementNoise(noise_told);
  const double dt = 1.0 / 30.0;
  FilterRun run;
  double still_se = 0.0, raw_se = 0.0, lag = 0.0, stop_se = 0.0;
  int still_n = 0, lag_n = 0, stop_n = 0;
  for (int i = 0; i < 150; ++i) {
    const double t = i * dt;  // still 0–2 s, moving 2–3 s, still 3–5 s
    const double x = t < 2.0 ? 0.0 : t < 3.0 ? 20.0 * (t - 2.0) : 20.0;
    const Eigen::Vector3d truth(x, 0.0, 0.0);
    Eigen::Matrix3Xd p(3, 1);
    p.col(0) = truth + Eigen::Vector3d(n(rng), n(rng), n(rng));
    const Eigen::Vector3d e = f.Filter(p, dt).col(0) - truth;
    if (t >= 1.0 && t < 2.0) {
      still_se += e.squaredNorm();
      raw_se += (p.col(0) - truth).squaredNorm();
      ++still_n;
    } else if (t >= 2.5 && t < 3.0) {
      lag += -e.x();
      ++lag_n;
    } else if (t >= 3.25) {
      stop_se += e.squaredNorm();
      ++stop_n;
      run.after_stop_max = std::max(run.after_stop_max, e.norm());
    }
  }
  run.still_rms = std::sqrt(still_se / still_n);
  run.raw_still_rms = std::sqrt(raw_se / still_n);
  run.lag = lag / lag_n;
  run.after_stop_rms = std::sqrt(stop_se / stop_n);
  return run;
}

TEST(TemporalFilter, ImmRestartsAtTheSampleAfterALoss) {
  FilterOptions imm;
  imm.kind = FilterKind::kImm;
  MarkerFilter f(1, imm);
  Eigen::Matrix3Xd p(3, 1);
  for (int i = 0; i < 20; ++i) {  // moving at 30 mm/s: the filter has a velocity
    p << i * 1.0, 0.0, 0.0;
    f.Filter(p, 1.0 / 30.0);
  }
  EXPECT_FALSE(f.Filter(Eigen::Matrix3Xd::Constant(3, 1, std::nan("")), 1.0 / 30.0).allFinite());
  p << -40.0, 7.0, 3.0;  // back somewhere else
  EXPECT_TRUE(f.Filter(p, 1.0 / 30.0).isApprox(p)) << "no velocity or position carried over the loss";
  p << -40.0, 7.0, 3.0;
  EXPECT_LT((f.Filter(p, 1.0 / 30.0) - p).norm(), 0.05);
}

TEST(TemporalFilter, ImmLetsASampleNeitherModelExpectsCountForLess) {
  // A still marker (σ 0.3 mm) whose sample jumps 6 mm for one frame, as a sticker's centroid
  // does under the edge of a passing hand: with the gate the estimate moves a fraction as far.
  const auto jump_seen = [](double gate) {
    FilterOptions imm;
    imm.kind = FilterKind::kImm;
    imm.noise_scale = 1.0;
    imm.outlier_gate = gate;
    MarkerFilter f(1, imm);
    f.SetMeasurementNoise(Eigen::Vector3d::Constant(0.3));
    std::mt19937 rng(3);
    std::normal_distribution<double> n(0.0, 0.3);
    Eigen::Matrix3Xd p(3, 1);
    for (int i = 0; i < 60; ++i) {
      p << n(rng), n(rng), n(rng);
      f.Filter(p, 1.0 / 30.0);
    }
    p << 6.0, 0.0, 0.0;
    return f.Filter(p, 1.0 / 30.0)(0, 0);
  };
  const double gated = jump_seen(FilterOptions{}.outlier_gate), ungated = jump_seen(1e12);
  EXPECT_GT(ungated, 1.0);
  EXPECT_LT(gated, 0.5 * ungated);
  EXPECT_GT(gated, 0.0) << "counts for less, not for nothing";
}

TEST(TemporalFilter, ImmFollowsASteadyMoveWithoutTheLagOfOneEuroAndSettlesWhenItStops) {
  FilterOptions imm;
  imm.kind = FilterKind::kImm;
  imm.noise_scale = 1.0;
  const FilterRun i = RunStillMoveStill(imm, Eigen::Vector3d::Constant(0.3));
  FilterOptions one_euro;
  one_euro.kind = FilterKind::kOneEuro;
  const FilterRun o = RunStillMoveStill(one_euro, Eigen::Vector3d::Constant(0.3));
  // Still: smoothed at least as hard as One-Euro.
  EXPECT_LT(i.still_rms, 0.5 * i.raw_still_rms);
  EXPECT_LT(i.still_rms, 1.1 * o.still_rms);
  // Moving at 20 mm/s: One-Euro trails by its time constant times the speed; the IMM follows.
  EXPECT_GT(o.lag, 1.0);
  EXPECT_LT(std::abs(i.lag), 0.25 * o.lag);
  // Stopped: from a quarter second on, no overshoot left.
  EXPECT_LT(i.after_stop_max, 0.6);
  EXPECT_LT(i.after_stop_rms, 0.45 * i.raw_still_rms);
}

TEST(TemporalFilter, ImmTakesEachAxisNoiseFromTheNeutralCapture) {
  // Told the noise is 0.05 mm on every axis, the filter smooths less than when told the true 0.3
  // mm (it trusts the samples more), and a bad value (0, NaN, < 0) falls back to measurement_noise_mm.
  FilterOptions imm;
  imm.kind = FilterKind::kImm;
  imm.noise_scale = 1.0;
  const FilterRun trusting = RunStillMoveStill(imm, Eigen::Vector3d::Constant(0.05));
  const FilterRun told = RunStillMoveStill(imm, Eigen::Vector3d::Constant(0.3));
  EXPECT_GT(trusting.still_rms, 2.0 * told.still_rms);
  const FilterRun fallback =
      RunStillMoveStill(imm, Eigen::Vector3d(std::numeric_limits<double>::infinity(), std::nan(""), -1.0));
  EXPECT_NEAR(fallback.still_rms, told.still_rms, 1e-9) << "measurement_noise_mm is 0.3";
  // Each marker and each axis has its own: two markers of the same true noise (0.3 mm), one
  // told 0.05 mm, and a marker noisy along z only (0.1, 0.1, 0.6 mm) told so or told 0.1 mm.
  {
    std::mt19937 rng(5);
    std::normal_distribution<double> n(0.0, 1.0);
    MarkerFilter two(2, imm);
    two.SetMeasurementNoise((Eigen::Matrix3Xd(3, 2) << 0.05, 0.3, 0.05, 0.3, 0.05, 0.3).finished());
    MarkerFilter depth_told(1, imm), depth_untold(1, imm);
    depth_told.SetMeasurementNoise(Eigen::Vector3d(0.1, 0.1, 0.6));
    depth_untold.SetMeasurementNoise(Eigen::Vector3d(0.1, 0.1, 0.1));
    Eigen::Vector2d se = Eigen::Vector2d::Zero();
    Eigen::Vector3d se_told = Eigen::Vector3d::Zero(), se_untold = Eigen::Vector3d::Zero();
    for (int i = 0; i < 300; ++i) {
      Eigen::Matrix3Xd p(3, 2);
      for (int k = 0; k < 6; ++k) p(k % 3, k / 3) = 0.3 * n(rng);
      const Eigen::Matrix3Xd q = two.Filter(p, 1.0 / 30.0);
      Eigen::Matrix3Xd d(3, 1);
      d << 0.1 * n(rng), 0.1 * n(rng), 0.6 * n(rng);
      const Eigen::Vector3d a = depth_told.Filter(d, 1.0 / 30.0).col(0), b = depth_untold.Filter(d, 1.0 / 30.0).col(0);
      if (i < 30) continue;
      se += q.colwise().squaredNorm().transpose();
      se_told += a.cwiseAbs2();
      se_untold += b.cwiseAbs2();
    }
    EXPECT_GT(se[0], 2.0 * se[1]) << "marker 0 was told it is cleaner: it is smoothed less";
    EXPECT_LT(se_told.z(), 0.6 * se_untold.z()) << "the noisy axis, known as such, is smoothed more";
  }
  MarkerFilter f(2, imm);
  EXPECT_THROW(f.SetMeasurementNoise(Eigen::Matrix3Xd::Constant(3, 3, 0.3)), InputError);
  FilterOptions bad = imm;
  bad.process_noise = 0.0;
  EXPECT_THROW(bad.Validate(), InputError);
  bad = imm;
  bad.noise_scale = std::nan("");
  try {
    bad.Validate();
    ADD_FAILURE() << "a NaN noise scale was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("IMM noise scale must be finite"), std::string::npos) << e.what();
  }
  EXPECT_EQ(ParseFilterKind("imm"), FilterKind::kImm);
  EXPECT_THROW(ParseFilterKind("kalman"), InputError);
}

}  // namespace
}  // namespace facecap
