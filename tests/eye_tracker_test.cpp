// The pupil in one view (FindPupil) against drawn eyes with known centres, the gaze angles
// against the face's own gaze rotation, and the eyeball geometry of EyeTracker on a rig.
#include "tracking/eye_tracker.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "muscle/deformer.h"
#include "muscle/face_io.h"
#include "util/error.h"

namespace facecap {
namespace {

// An eye drawn into a grey image, each pixel the mean of 8×8 samples: skin, the sclera between
// two lid arcs, the iris disc, the pupil disc. Lids cover the iris above `lid_top` and below
// `lid_bottom` (pixels from the iris centre; the skin shows there).
struct DrawnEye {
  Eigen::Vector2d centre;  // iris and pupil centre, facecap pixels
  double iris_r = 4.5, pupil_r = 1.85;
  double lid_top = -3.0, lid_bottom = 3.5;
  double skin = 175, sclera = 225, iris = 105, pupil = 12;
  double noise = 0.0;
  unsigned seed = 1;
};

Image Draw(const DrawnEye& e, int w = 64, int h = 48) {
  Image image(w, h, PixelFormat::kGrey);
  std::mt19937 rng(e.seed);
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Vector2d eye_centre(w / 2.0, h / 2.0);  // the opening's centre: the iris may move
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      double sum = 0.0;
      for (int sy = 0; sy < 8; ++sy) {
        for (int sx = 0; sx < 8; ++sx) {
          const double px = x + (sx + 0.5) / 8.0, py = y + (sy + 0.5) / 8.0;
          const double ox = px - eye_centre.x();
          // The opening: between two arcs meeting 12 px either side of its centre.
          const double open = std::max(0.0, 1.0 - (ox / 12.0) * (ox / 12.0));
          const double dy = py - e.centre.y();
          const bool inside = std::abs(ox) < 12.0 && py > eye_centre.y() + e.lid_top * open - 0.0 &&
                              py < eye_centre.y() + e.lid_bottom * open;
          const bool under_lid = dy < e.lid_top || dy > e.lid_bottom;
          double v = e.skin;
          if (inside && !under_lid) {
            const double d = std::hypot(px - e.centre.x(), py - e.centre.y());
            v = d <= e.pupil_r ? e.pupil : d <= e.iris_r ? e.iris : e.sclera;
          }
          sum += v;
        }
      }
      const double v = sum / 64.0 + e.noise * n(rng);
      image.row(y)[x] = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
    }
  }
  return image;
}

TEST(FindPupil, PlacesThePupilWithinAFewHundredthsOfAPixelWhereverItSits) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  // With 2 grey levels of noise the centroid's own scatter is about 0.03 px per axis.
  double worst = 0.0, sum2 = 0.0;
  for (int k = 0; k < 40; ++k) {
    DrawnEye e;
    e.centre = Eigen::Vector2d(32.0 + u(rng), 24.0 + 0.25 * u(rng));  // the pupil clear of the lids
    e.noise = 2.0;
    e.seed = static_cast<unsigned>(k + 1);
    const Image image = Draw(e);
    const PupilObservation p = FindPupil(image, {32.0, 24.0}, 7.0, e.iris_r, e.pupil_r);
    ASSERT_TRUE(p.found) << k;
    EXPECT_GT(p.pupil_contrast, 60.0);
    worst = std::max(worst, (p.pixel - e.centre).norm());
    sum2 += (p.pixel - e.centre).squaredNorm();
  }
  EXPECT_LT(std::sqrt(sum2 / 40), 0.05);
  EXPECT_LT(worst, 0.12);
}

TEST(FindPupil, ALidOverTheIrisDoesNotMoveThePupil) {
  // The upper lid down to 1.5 px above the centre: a third of the iris hidden.
  DrawnEye e;
  e.centre = Eigen::Vector2d(33.3, 24.6);
  e.lid_top = -2.2;
  e.lid_bottom = 2.6;
  const PupilObservation p = FindPupil(Draw(e), {32.0, 24.0}, 7.0, e.iris_r, e.pupil_r);
  ASSERT_TRUE(p.found);
  EXPECT_LT((p.pixel - e.centre).norm(), 0.1);
}

TEST(FindPupil, APupilPartlyUnderTheLidIsPlacedByWhatShows) {
  // Looking down under a lid that stays: the lid 1 px above the pupil's centre hides its top
  // quarter. Its coverage centroid would sit 0.3 px low; the disc fitted clear of the lid does not.
  for (const double x : {31.3, 32.0, 32.6}) {
    DrawnEye e;
    e.centre = Eigen::Vector2d(x, 24.3);
    e.lid_top = -1.0;
    e.lid_bottom = 4.5;
    e.noise = 1.0;
    const PupilObservation p = FindPupil(Draw(e), {32.0, 24.0}, 7.0, e.iris_r, e.pupil_r);
    ASSERT_TRUE(p.found) << x;
    EXPECT_LT((p.pixel - e.centre).norm(), 0.12) << x << ": " << p.pixel.transpose();
  }
}

TEST(FindPupil, TheUpperHalfShowsUnderALowerLidAndHidesUnderAnUpperOne) {
  DrawnEye open;
  open.centre = Eigen::Vector2d(32.3, 24.4);
  open.lid_top = -4.5;
  open.lid_bottom = 4.6;
  const PupilObservation a = FindPupil(Draw(open), {32.0, 24.0}, 7.0, open.iris_r, open.pupil_r);
  DrawnEye down = open;  // looking down: the lower lid over the pupil's lower third
  down.lid_bottom = 0.6;
  const PupilObservation b = FindPupil(Draw(down), {32.0, 24.0}, 7.0, down.iris_r, down.pupil_r);
  DrawnEye closing = open;  // the upper lid down to 0.6 px above the centre
  closing.lid_top = -0.6;
  const PupilObservation c = FindPupil(Draw(closing), {32.0, 24.0}, 7.0, closing.iris_r, closing.pupil_r);
  ASSERT_TRUE(a.found && b.found && c.found);
  EXPECT_NEAR(a.upper_visible, 1.0, 0.1);
  EXPECT_GT(b.upper_visible, 0.8 * a.upper_visible) << "a lower lid hides the lower half";
  EXPECT_LT(c.upper_visible, 0.6 * a.upper_visible) << "an upper lid as far from the centre hides the upper";
}

TEST(FindPupil, APupilInTheNarrowCornerOfTheOpeningStillShowsItsUpperHalf) {
  // Looking far to a side, the pupil sits where the opening narrows toward its corner: both lids
  // come within a few tenths of a pixel of its rim, so that almost every pixel about it lies beside
  // a lid and the disc cannot be fitted clear of them. Nothing covers it, though: the view must
  // read an open eye (its upper half showing as in the wide-open eye), not a shut one.
  DrawnEye wide;
  wide.centre = Eigen::Vector2d(32.3, 24.2);
  wide.lid_top = -4.5;
  wide.lid_bottom = 4.5;
  wide.iris_r = 4.0;
  wide.pupil_r = 1.8;
  const PupilObservation open = FindPupil(Draw(wide), {32.0, 24.0}, 7.0, wide.iris_r, wide.pupil_r);
  ASSERT_TRUE(open.found);
  int placed = 0;
  for (int k = 0; k < 40; ++k) {
    DrawnEye e = wide;
    e.centre = Eigen::Vector2d(38.0 + 0.07 * k, 24.2);  // 6–8.7 px from the opening's centre
    e.lid_top = -2.8;  // the arcs at the pupil: about 0.3 px above its top, at its bottom
    e.lid_bottom = 3.0;
    e.iris = 85;
    e.noise = 4.0;
    e.seed = static_cast<unsigned>(k + 1);
    const PupilObservation p = FindPupil(Draw(e), {38.0, 24.0}, 7.0, e.iris_r, e.pupil_r);
    EXPECT_GT(p.upper_visible, 0.75 * open.upper_visible) << "x " << e.centre.x();
    placed += p.found ? 1 : 0;
  }
  EXPECT_GE(placed, 36) << "where the disc can be fitted, the pupil is placed for the gaze";
}

TEST(FindPupil, APupilUnderTheLidIsNotFound) {
  DrawnEye e;
  e.centre = Eigen::Vector2d(32.5, 24.5);
  e.lid_top = 1.2;  // closing: the lid below the pupil's top
  e.lid_bottom = 1.6;
  const PupilObservation p = FindPupil(Draw(e), {32.0, 24.0}, 7.0, e.iris_r, e.pupil_r);
  EXPECT_FALSE(p.found);
  EXPECT_LT(p.visible_fraction, 0.35);
}

// The light scales what every surface sends back; the pupil sends back nothing.
DrawnEye Lit(DrawnEye e, double light) {
  e.skin *= light;
  e.sclera *= light;
  e.iris *= light;
  e.pupil *= light;
  return e;
}

TEST(FindPupil, TheIrisContrastAndThePupilsBlacknessStayAsTheLightDims) {
  DrawnEye e;
  e.centre = Eigen::Vector2d(32.3, 24.6);
  e.noise = 1.0;
  const PupilObservation bright = FindPupil(Draw(e), {32.0, 24.0}, 7.0, e.iris_r, e.pupil_r);
  const PupilObservation dim = FindPupil(Draw(Lit(e, 0.45)), {32.0, 24.0}, 7.0, e.iris_r, e.pupil_r);
  ASSERT_TRUE(bright.found);
  ASSERT_TRUE(dim.found);
  EXPECT_LT(dim.iris_contrast, 0.6 * bright.iris_contrast) << "the grey levels fall with the light";
  EXPECT_NEAR(dim.iris_relative_contrast, bright.iris_relative_contrast, 0.1 * bright.iris_relative_contrast);
  EXPECT_LE(bright.pupil_to_ring, EyeTracker::kBlackPupil);
  EXPECT_LE(dim.pupil_to_ring, EyeTracker::kBlackPupil);
  // A socket in shade: the skin and sclera about the iris darken, the iris less; the pupil is
  // black still.
  DrawnEye shaded = Lit(e, 0.6);
  shaded.skin *= 0.6;
  shaded.sclera *= 0.7;
  const PupilObservation s = FindPupil(Draw(shaded), {32.0, 24.0}, 7.0, e.iris_r, e.pupil_r);
  ASSERT_TRUE(s.found);
  EXPECT_LT(s.iris_relative_contrast, 0.65 * bright.iris_relative_contrast) << "the shade must bite";
  EXPECT_LE(s.pupil_to_ring, EyeTracker::kBlackPupil);
  // A shut lid with a crease across it, dim or bright, has no black pupil.
  DrawnEye shut = e;
  shut.lid_top = 0.2;
  shut.lid_bottom = 0.9;
  shut.pupil = shut.iris = shut.sclera = 95;  // the crease: a dark band where the lids meet
  for (double light : {1.0, 0.45}) {
    const PupilObservation p = FindPupil(Draw(Lit(shut, light)), {32.0, 24.0}, 7.0, e.iris_r, e.pupil_r);
    EXPECT_GT(p.pupil_to_ring, EyeTracker::kBlackPupil) << light;
  }
}

TEST(FindPupil, ADarkIrisIsPlacedByItsOwnDisc) {
  DrawnEye e;
  e.centre = Eigen::Vector2d(31.2, 23.7);
  e.iris = 20;  // as dark as the pupil
  e.lid_top = -4.5;
  e.lid_bottom = 4.6;
  const PupilObservation p = FindPupil(Draw(e), {32.0, 24.0}, 7.0, e.iris_r, e.pupil_r);
  ASSERT_TRUE(p.found);
  EXPECT_EQ(p.pupil_contrast, 0.0);
  EXPECT_LT((p.pixel - e.centre).norm(), 0.1);
}

TEST(FindPupil, SkinAloneHasNoPupil) {
  Image image(64, 48, PixelFormat::kGrey);
  std::fill(image.data.begin(), image.data.end(), std::uint8_t{170});
  EXPECT_FALSE(FindPupil(image, {32.0, 24.0}, 7.0, 4.5, 1.85).found);
  EXPECT_FALSE(FindPupil(Image(), {32.0, 24.0}, 7.0, 4.5, 1.85).found);
  EXPECT_FALSE(FindPupil(image, {std::nan(""), 24.0}, 7.0, 4.5, 1.85).found);
}

TEST(FindPupil, ReadsEveryPixelFormatsLuma) {
  DrawnEye e;
  e.centre = Eigen::Vector2d(32.7, 24.2);
  const Image grey = Draw(e);
  Image bgr(grey.width, grey.height, PixelFormat::kBgr), yuyv(grey.width, grey.height, PixelFormat::kYuyv);
  for (int y = 0; y < grey.height; ++y) {
    for (int x = 0; x < grey.width; ++x) {
      const std::uint8_t v = grey.row(y)[x];
      for (int c = 0; c < 3; ++c) bgr.row(y)[3 * x + c] = v;
      yuyv.row(y)[2 * x] = v;
      yuyv.row(y)[2 * x + 1] = 128;
    }
  }
  for (const Image* image : std::vector<const Image*>{&grey, &bgr, &yuyv}) {
    const PupilObservation p = FindPupil(*image, {32.0, 24.0}, 7.0, e.iris_r, e.pupil_r);
    ASSERT_TRUE(p.found);
    EXPECT_LT((p.pixel - e.centre).norm(), 0.05);
  }
}

TEST(GazeAnglesOf, InvertsTheFacesGazeRotation) {
  const LoadedFace face = LoadFace("default");
  const FaceModel& f = face.face;
  ASSERT_TRUE(f.HasGaze());
  for (double yaw : {-0.5, -0.1, 0.0, 0.2, 0.55}) {
    for (double pitch : {-0.4, 0.0, 0.15, 0.4}) {
      Eigen::VectorXd dofs = f.NeutralDofs();
      dofs[f.GazeYawDof()] = yaw;
      dofs[f.GazePitchDof()] = pitch;
      const Eigen::Vector2d a = GazeAnglesOf(GazeRotation(f, dofs) * Eigen::Vector3d::UnitZ());
      EXPECT_NEAR(a.x(), yaw, 1e-12);
      EXPECT_NEAR(a.y(), pitch, 1e-12);
    }
  }
}

// The open pupil's share by gaze: bilinear between the grid's nodes (exact for a bilinear
// function), the gaze clamped onto the grid, 1 without one.
TEST(OpenPupilShares, InterpolatesBilinearlyAndClampsOntoTheGrid) {
  OpenPupilShares g;
  g.yaw_min = -0.6;
  g.pitch_min = -0.4;
  g.step = 0.1;
  g.yaws = 13;
  g.pitches = 9;
  auto f = [](double y, double p) { return 0.7 + 0.2 * y - 0.3 * p + 0.5 * y * p; };
  for (int p = 0; p < g.pitches; ++p) {
    for (int y = 0; y < g.yaws; ++y) g.share.push_back(f(g.yaw_min + 0.1 * y, g.pitch_min + 0.1 * p));
  }
  for (const double yaw : {-0.6, -0.33, 0.0, 0.17, 0.6}) {
    for (const double pitch : {-0.4, -0.05, 0.21, 0.4}) EXPECT_NEAR(g.At(yaw, pitch), f(yaw, pitch), 1e-12);
  }
  EXPECT_NEAR(g.At(0.9, -0.7), f(0.6, -0.4), 1e-12) << "beyond the range: its edge";
  EXPECT_DOUBLE_EQ(g.At(std::nan(""), 0.0), 1.0);
  EXPECT_DOUBLE_EQ(OpenPupilShares{}.At(0.3, 0.2), 1.0) << "no grid";
  g.share.pop_back();
  EXPECT_DOUBLE_EQ(g.At(0.3, 0.2), 1.0) << "a grid of the wrong size is no grid";
}

// A lid shut is shut for every camera: a view that lost the iris while another sees the pupil
// missed it; only when every view lost it is the eye shut.
TEST(CombineViewClosures, AViewThatLostTheIrisCountsOnlyWhenEveryViewLostIt) {
  EXPECT_DOUBLE_EQ(CombineViewClosures({{0.1, false}, {0.3, false}}), 0.2);
  EXPECT_DOUBLE_EQ(CombineViewClosures({{0.1, false}, {1.0, true}}), 0.1) << "one view missed the iris";
  EXPECT_DOUBLE_EQ(CombineViewClosures({{0.8, false}, {1.0, true}}), 0.8) << "closing: the other view says how far";
  EXPECT_DOUBLE_EQ(CombineViewClosures({{1.0, true}, {1.0, true}}), 1.0) << "shut";
  EXPECT_DOUBLE_EQ(CombineViewClosures({{1.0, true}}), 1.0);
  EXPECT_TRUE(std::isnan(CombineViewClosures({})));
}

// At 30 frames/s a lid that swings its range in 50 ms moves at most 2/3 of it per frame.
TEST(LimitLidSwing, TheLidMovesNoFasterThanItsFastestSwing) {
  const double dt = 1.0 / 30.0;
  EXPECT_NEAR(LimitLidSwing(0.1, 1.0, dt, 0.05), 0.1 + 2.0 / 3.0, 1e-12) << "a one-frame jump is held back";
  EXPECT_NEAR(LimitLidSwing(0.9, 0.0, dt, 0.05), 0.9 - 2.0 / 3.0, 1e-12) << "and so is the way back";
  EXPECT_DOUBLE_EQ(LimitLidSwing(0.2, 0.6, dt, 0.05), 0.6) << "a real blink's 80 ms closing passes";
  EXPECT_DOUBLE_EQ(LimitLidSwing(0.0, 1.0, 0.2, 0.05), 1.0) << "after a gap of frames the lid may have shut";
  EXPECT_DOUBLE_EQ(LimitLidSwing(0.0, 1.0, dt, 0.0), 1.0) << "0: no limit";
  EXPECT_DOUBLE_EQ(LimitLidSwing(0.0, 1.0, -dt, 0.05), 1.0) << "time going back (a seek): no limit";
  EXPECT_DOUBLE_EQ(LimitLidSwing(0.0, 1.0, 0.0, 0.05), 1.0) << "the first frame";
}

TEST(EyeTrackerOptions, RefusesNonsense) {
  EyeTrackerOptions o;
  o.search_radius_mm = 0.0;
  EXPECT_THROW(o.Validate(), InputError);
  o = {};
  o.min_visible_fraction = 1.5;
  EXPECT_THROW(o.Validate(), InputError);
  o = {};
  o.min_pupil_contrast = -1.0;
  EXPECT_THROW(o.Validate(), InputError);
  o = {};
  o.min_lid_swing_s = -0.05;
  EXPECT_THROW(o.Validate(), InputError);
}

}  // namespace
}  // namespace facecap
