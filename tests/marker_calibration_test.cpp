// tracking/marker_calibration.h: the rig's pose from the stickers of a take with head motion,
// against the rig that made the images.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "muscle/face_io.h"
#include "pipeline/pipeline.h"
#include "test_faces.h"
#include "tracking/marker_calibration.h"
#include "util/error.h"

namespace facecap {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// A webcam pair unlike the paper's: side by side, 120 mm apart, toed in, the right camera
// with another focal length and a little distortion.
StereoRig WebcamRig() {
  StereoRig rig;
  rig.left.k << 800, 0, 319.5, 0, 800, 239.5, 0, 0, 1;
  rig.right.k << 760, 0, 325.0, 0, 762, 236.0, 0, 0, 1;
  rig.right.distortion << -0.05, 0.01, 0, 0, 0;
  rig.r = (Eigen::AngleAxisd(-6.0 * kDeg, Eigen::Vector3d::UnitY()) *
           Eigen::AngleAxisd(1.0 * kDeg, Eigen::Vector3d::UnitX()))
              .toRotationMatrix();
  rig.t = rig.r * Eigen::Vector3d(-120.0, 2.0, 1.0);  // right camera centre 120 mm to +x
  return rig;
}

struct Take {
  std::vector<StereoBlobs> frames;
  MarkerTemplate templ;
};

// The template's stickers on a rigid head a metre away that turns and nods (`motion` scales the
// angles; 0: still), projected with `noise_px` of centroid noise; the right view's blobs shuffled.
Take MakeTake(const StereoRig& rig, int count, double motion, double noise_px, std::uint32_t seed = 1) {
  Take take;
  take.templ = TemplateForFace(LoadTestFace("default").face);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_px);
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const TemplateMarker& m : take.templ.markers) centre += m.layout / take.templ.size();
  for (int f = 0; f < count; ++f) {
    const double t = f / 30.0;
    const Eigen::Matrix3d turn =
        (Eigen::AngleAxisd(motion * 20.0 * kDeg * std::sin(0.9 * t), Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(motion * 12.0 * kDeg * std::sin(1.7 * t + 1.0), Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(motion * 8.0 * kDeg * std::sin(0.6 * t), Eigen::Vector3d::UnitZ()))
            .toRotationMatrix();
    const Eigen::Vector3d place(-60.0 + motion * 40.0 * std::sin(0.5 * t), motion * 30.0 * std::sin(0.8 * t),
                                1000.0 + motion * 80.0 * std::sin(0.35 * t));
    StereoBlobs b;
    for (const TemplateMarker& m : take.templ.markers) {
      const Eigen::Vector3d x = turn * (m.layout - centre) + place;
      b.left.push_back(rig.ProjectLeft(x) + Eigen::Vector2d(noise(rng), noise(rng)));
      b.right.push_back(rig.ProjectRight(x) + Eigen::Vector2d(noise(rng), noise(rng)));
    }
    std::shuffle(b.right.begin(), b.right.end(), rng);
    take.frames.push_back(std::move(b));
  }
  return take;
}

double RotationErrorDeg(const StereoRig& a, const StereoRig& b) {
  return Eigen::AngleAxisd(a.r * b.r.transpose()).angle() / kDeg;
}

TEST(MarkerCalibration, MatchesTheBlobsOfOneFrameByTheirCommonShift) {
  const StereoRig rig = WebcamRig();
  Take take = MakeTake(rig, 1, 0.0, 0.0);
  StereoBlobs b = take.frames[0];
  // The right view unshuffled, with a blue object of the background and one sticker missing.
  b.right.clear();
  const Eigen::Vector3d centre(-60.0, 0.0, 1000.0);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const TemplateMarker& m : take.templ.markers) mean += m.layout / take.templ.size();
  for (const TemplateMarker& m : take.templ.markers) b.right.push_back(rig.ProjectRight(m.layout - mean + centre));
  b.right.erase(b.right.begin() + 4);
  b.right.emplace_back(30.0, 400.0);
  const std::vector<int> j = MatchBlobsByShift(b.left, b.right, 12.0);
  ASSERT_EQ(j.size(), b.left.size());
  for (int i = 0; i < static_cast<int>(j.size()); ++i) {
    SCOPED_TRACE(take.templ.markers[static_cast<size_t>(i)].name);
    const int expected = i < 4 ? i : (i == 4 ? -1 : i - 1);  // the fifth sticker is not in the right view
    EXPECT_EQ(j[static_cast<size_t>(i)], expected);
  }
  EXPECT_TRUE(std::all_of(j.begin(), j.end(), [&](int k) { return k != static_cast<int>(b.right.size()) - 1; }))
      << "the background's blob is matched to nothing";
}

TEST(MarkerCalibration, RecoversTheRigFromTwentySecondsOfHeadMotion) {
  const StereoRig truth = WebcamRig();
  const Take take = MakeTake(truth, 600, 1.0, 0.15);
  const int a = take.templ.Index("left_outer_eye"), b = take.templ.Index("right_outer_eye");
  ASSERT_GE(a, 0);
  ASSERT_GE(b, 0);
  MarkerCalibrationOptions o;
  o.sticker_a = "left_outer_eye";
  o.sticker_b = "right_outer_eye";
  o.sticker_distance_mm =
      (take.templ.markers[static_cast<size_t>(a)].layout - take.templ.markers[static_cast<size_t>(b)].layout).norm();
  MarkerCalibrationSummary s;
  const StereoRig rig = CalibrateRigFromMarkers(take.frames, truth.left, truth.right, take.templ, o, &s);
  EXPECT_LT(RotationErrorDeg(rig, truth), 0.05);
  EXPECT_LT(std::acos(std::min(1.0, rig.t.normalized().dot(truth.t.normalized()))) / kDeg, 0.2);
  EXPECT_NEAR(rig.baseline_mm(), truth.baseline_mm(), 0.01 * truth.baseline_mm());
  EXPECT_LT(s.epipolar_rms_px, 0.3);
  EXPECT_EQ(s.frames, 600);
  EXPECT_EQ(s.frames_matched, 600);
  EXPECT_GT(s.correspondences, 0.99 * 600 * 13);
  EXPECT_GT(s.scale_frames, 500);
  EXPECT_NE(s.BriefReport().find("left_outer_eye to right_outer_eye"), std::string::npos) << s.BriefReport();
  EXPECT_TRUE(rig.left.k.isApprox(truth.left.k)) << "the intrinsics are kept";

  // The typed baseline sets the scale exactly.
  MarkerCalibrationOptions typed;
  typed.baseline_mm = 118.0;
  const StereoRig by_baseline = CalibrateRigFromMarkers(take.frames, truth.left, truth.right, take.templ, typed, &s);
  EXPECT_NEAR(by_baseline.baseline_mm(), 118.0, 1e-9);
  EXPECT_LT(RotationErrorDeg(by_baseline, truth), 0.05);
}

TEST(MarkerCalibration, RefusesWhatCannotFixTheRigAndSaysWhatToRecord) {
  const StereoRig truth = WebcamRig();
  auto error_of = [&](const Take& take, const MarkerCalibrationOptions& o) {
    try {
      CalibrateRigFromMarkers(take.frames, truth.left, truth.right, take.templ, o, nullptr);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  MarkerCalibrationOptions o;
  o.baseline_mm = 120.0;
  EXPECT_NE(error_of(MakeTake(truth, 10, 1.0, 0.1), o).find("sticker matches"), std::string::npos);
  Take empty = MakeTake(truth, 100, 1.0, 0.1);
  for (StereoBlobs& b : empty.frames) b.right.resize(3);  // the right camera sees almost nothing
  EXPECT_NE(error_of(empty, o).find("both cameras see the stickers"), std::string::npos);
  Take cluttered = MakeTake(truth, 100, 1.0, 0.1);
  for (StereoBlobs& b : cluttered.frames) {
    for (int k = 0; k < 40; ++k) b.right.emplace_back(10.0 + 15.0 * k, 20.0 + 7.0 * (k % 5));  // a blue poster
  }
  EXPECT_NE(error_of(cluttered, o).find("100 frames showed more than three blobs a sticker"), std::string::npos)
      << error_of(cluttered, o);
  // A flat picture of a face held still.
  Take flat = MakeTake(truth, 300, 0.0, 0.1);
  for (TemplateMarker& m : flat.templ.markers) m.layout.z() = 0.0;
  flat = [&] {
    Take t = flat;
    t.frames.clear();
    std::mt19937 rng(3);
    std::normal_distribution<double> noise(0.0, 0.1);
    for (int f = 0; f < 300; ++f) {
      StereoBlobs b;
      for (const TemplateMarker& m : t.templ.markers) {
        const Eigen::Vector3d x = m.layout + Eigen::Vector3d(-60.0, 0.0, 1000.0);
        b.left.push_back(truth.ProjectLeft(x) + Eigen::Vector2d(noise(rng), noise(rng)));
        b.right.push_back(truth.ProjectRight(x) + Eigen::Vector2d(noise(rng), noise(rng)));
      }
      t.frames.push_back(b);
    }
    return t;
  }();
  const std::string flat_error = error_of(flat, o);
  EXPECT_NE(flat_error.find("turns and nods"), std::string::npos) << flat_error;
  // A sticker the template does not have, and options that contradict each other.
  MarkerCalibrationOptions named;
  named.sticker_a = "left_outer_eye";
  named.sticker_b = "left_ear";
  named.sticker_distance_mm = 120.0;
  const std::string unknown = error_of(MakeTake(truth, 100, 1.0, 0.1), named);
  EXPECT_NE(unknown.find("no sticker named 'left_ear'"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("right_outer_eye"), std::string::npos) << "the names it has are listed";
  named.baseline_mm = 120.0;
  EXPECT_NE(error_of(MakeTake(truth, 100, 1.0, 0.1), named).find("not both"), std::string::npos);
  MarkerCalibrationOptions none;
  EXPECT_NE(error_of(MakeTake(truth, 100, 1.0, 0.1), none).find("give the scale"), std::string::npos);
}

}  // namespace
}  // namespace facecap
