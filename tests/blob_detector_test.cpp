// Blob detection (tracking/blob_detector.h) on anti-aliased discs, and against the OpenCV baseline.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "tracking/blob_detector.h"
#include "tracking/colour_predicate.h"
#include "util/error.h"

namespace facecap {
namespace {

constexpr double kSubPixelTol = 0.05;  // px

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

}  // namespace
}  // namespace facecap
