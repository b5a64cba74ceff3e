// tracking/marker_tracker.h on its own: blue discs drawn (anti-aliased, OpenCV) at the
// projections of the default head's markers in the paper's rig, then initialisation, tracking
// of a moving head, a marker hidden and found again, a blue thing in the background, and a
// restart after every marker is lost. Ground truth is the 3-D point each disc was drawn at.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <set>
#include <vector>

#include "capture/yuv.h"
#include "pipeline/pipeline.h"
#include "test_faces.h"
#include "tracking/colour_predicate.h"
#include "tracking/marker_tracker.h"
#include "util/error.h"

namespace facecap {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
// Each label on its own marker: the nearest other marker is over 10 mm away, and a disc's
// centroid in a YUYV image is within a tenth of a pixel, up to 1 mm of depth in this rig.
constexpr double kLabelTolMm = 2.5;

struct Scene {
  StereoRig rig = StereoRig::PaperDefault();
  MarkerTemplate templ = TemplateForFace(LoadTestFace("default").face);
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Scene() {
    for (const TemplateMarker& m : templ.markers) centre += m.layout / templ.size();
  }
  // The markers' world positions for the head turned by `yaw` (rad) and moved by `shift` mm.
  Eigen::Matrix3Xd Markers(double yaw, const Eigen::Vector3d& shift) const {
    Eigen::Matrix3Xd x(3, templ.size());
    const Eigen::Matrix3d r = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()).toRotationMatrix();
    for (int k = 0; k < templ.size(); ++k) {
      x.col(k) = r * (templ.markers[static_cast<size_t>(k)].layout - centre) + Eigen::Vector3d(0, 0, 1000) + shift;
    }
    return x;
  }
  // Both views: grey wall, a disc of 3 px radius (an 8 mm sticker at a metre) per marker not in `hidden`, and optional
  // extra blue discs (left view pixels, and the same in the right one shifted by `extra_shift`).
  StereoFrame Render(const Eigen::Matrix3Xd& markers, std::uint64_t sequence, const std::set<int>& hidden = {},
                     const std::vector<cv::Point2d>& extra = {}) const {
    StereoFrame f;
    for (int v = 0; v < 2; ++v) {
      cv::Mat bgr(rig.left.height, rig.left.width, CV_8UC3, cv::Scalar(150, 155, 160));
      auto disc = [&](const Eigen::Vector2d& px) {
        // facecap pixels (centres at +0.5) to OpenCV's, with 4 bits of sub-pixel position.
        const cv::Point c(static_cast<int>(std::lround((px.x() - 0.5) * 16)),
                          static_cast<int>(std::lround((px.y() - 0.5) * 16)));
        cv::circle(bgr, c, 3 * 16, cv::Scalar(200, 60, 30), cv::FILLED, cv::LINE_AA, 4);
      };
      for (int k = 0; k < markers.cols(); ++k) {
        if (hidden.count(k)) continue;
        disc(v == 0 ? rig.ProjectLeft(markers.col(k)) : rig.ProjectRight(markers.col(k)));
      }
      for (const cv::Point2d& p : extra) disc(Eigen::Vector2d(p.x, p.y + (v == 0 ? 0.0 : -60.0)));
      Image img(bgr.cols, bgr.rows, PixelFormat::kBgr);
      for (int y = 0; y < bgr.rows; ++y) std::memcpy(img.row(y), bgr.ptr(y), static_cast<size_t>(bgr.cols) * 3);
      CameraFrame& cam = v == 0 ? f.left : f.right;
      BgrToYuyv(img, &cam.image);
      cam.timestamp_ns = static_cast<std::int64_t>(sequence) * 33'333'333;
      cam.sequence = sequence;
    }
    f.sequence = sequence;
    return f;
  }
};

double WorstError(const TrackingResult& r, const Eigen::Matrix3Xd& truth, int* tracked = nullptr) {
  double worst = 0.0;
  int n = 0;
  for (int k = 0; k < truth.cols(); ++k) {
    if (r.lost[static_cast<size_t>(k)]) continue;
    worst = std::max(worst, (r.world.col(k) - truth.col(k)).norm());
    ++n;
  }
  if (tracked != nullptr) *tracked = n;
  return worst;
}

TEST(MarkerTracker, LabelsEveryMarkerFromTheFirstFrameAndFollowsAMovingHead) {
  const Scene scene;
  MarkerTracker tracker(scene.rig, ColourPredicate::DefaultBlue(), scene.templ);
  const Eigen::Matrix3Xd start = scene.Markers(0.0, Eigen::Vector3d::Zero());
  TrackingResult r = tracker.Track(scene.Render(start, 0));
  ASSERT_TRUE(r.initialised) << r.status;
  int tracked = 0;
  EXPECT_LT(WorstError(r, start, &tracked), kLabelTolMm);
  EXPECT_EQ(tracked, scene.templ.size());
  // The head turns 15° and moves 30 mm over 40 frames (up to 4 px a frame at the chin).
  for (int f = 1; f <= 40; ++f) {
    const double a = f / 40.0;
    const Eigen::Matrix3Xd x = scene.Markers(15.0 * kDeg * a, Eigen::Vector3d(30.0 * a, -10.0 * a, 20.0 * a));
    r = tracker.Track(scene.Render(x, static_cast<std::uint64_t>(f)));
    SCOPED_TRACE(f);
    ASSERT_TRUE(r.initialised);
    EXPECT_LT(WorstError(r, x, &tracked), kLabelTolMm);
    EXPECT_EQ(tracked, scene.templ.size());
    for (double e : r.reprojection_px) EXPECT_LT(e, 0.5);
  }
}

TEST(MarkerTracker, AHiddenMarkerIsFlaggedLostAndFoundAgain) {
  const Scene scene;
  MarkerTracker tracker(scene.rig, ColourPredicate::DefaultBlue(), scene.templ);
  const int chin = scene.templ.Index("chin");
  ASSERT_GE(chin, 0);
  TrackingResult r;
  for (int f = 0; f < 30; ++f) {
    const Eigen::Matrix3Xd x = scene.Markers(0.2 * kDeg * f, Eigen::Vector3d::Zero());
    std::set<int> hidden;
    if (f >= 10 && f < 15) hidden.insert(chin);
    r = tracker.Track(scene.Render(x, static_cast<std::uint64_t>(f), hidden));
    ASSERT_TRUE(r.initialised) << f;
    SCOPED_TRACE(f);
    EXPECT_EQ(r.lost[static_cast<size_t>(chin)], f >= 10 && f < 15);
    if (!r.lost[static_cast<size_t>(chin)]) {
      EXPECT_LT((r.world.col(chin) - x.col(chin)).norm(), kLabelTolMm);
    }
    EXPECT_TRUE(r.world.col(chin).allFinite()) << "a lost marker keeps a position";
  }
}

TEST(MarkerTracker, ABlueThingInTheBackgroundIsNoMarker) {
  const Scene scene;
  MarkerTracker tracker(scene.rig, ColourPredicate::DefaultBlue(), scene.templ);
  // A blue disc on the wall far from the face, in both views (another depth: another shift).
  const std::vector<cv::Point2d> poster = {{60.0, 420.0}};
  for (int f = 0; f < 10; ++f) {
    const Eigen::Matrix3Xd x = scene.Markers(0.0, Eigen::Vector3d(f * 1.0, 0.0, 0.0));
    const TrackingResult r = tracker.Track(scene.Render(x, static_cast<std::uint64_t>(f), {}, poster));
    ASSERT_TRUE(r.initialised) << r.status;
    int tracked = 0;
    EXPECT_LT(WorstError(r, x, &tracked), kLabelTolMm) << f;
    EXPECT_EQ(tracked, scene.templ.size()) << f;
  }
}

TEST(MarkerTracker, StartsOverWhenEveryMarkerIsLostAndRefusesTooFewCandidates) {
  const Scene scene;
  TrackerOptions o;
  o.reinitialise_after_frames = 5;
  MarkerTracker tracker(scene.rig, ColourPredicate::DefaultBlue(), scene.templ, o);
  const Eigen::Matrix3Xd x = scene.Markers(0.0, Eigen::Vector3d::Zero());
  ASSERT_TRUE(tracker.Track(scene.Render(x, 0)).initialised);
  std::set<int> all;
  for (int k = 0; k < scene.templ.size(); ++k) all.insert(k);
  TrackingResult r;
  for (int f = 1; f <= 6; ++f) r = tracker.Track(scene.Render(x, static_cast<std::uint64_t>(f), all));
  EXPECT_FALSE(r.initialised) << "after 5 frames with every marker lost it starts over: " << r.status;
  // Half the stickers are not enough to label the template.
  std::set<int> half;
  for (int k = 0; k < scene.templ.size(); k += 2) half.insert(k);
  r = tracker.Track(scene.Render(x, 7, half));
  EXPECT_FALSE(r.initialised) << r.status;
  EXPECT_FALSE(r.status.empty());
  // The face again: labelled again from scratch, and right.
  const Eigen::Matrix3Xd moved = scene.Markers(5.0 * kDeg, Eigen::Vector3d(-40.0, 0.0, 50.0));
  r = tracker.Track(scene.Render(moved, 8));
  ASSERT_TRUE(r.initialised) << r.status;
  int tracked = 0;
  EXPECT_LT(WorstError(r, moved, &tracked), kLabelTolMm);
  EXPECT_EQ(tracked, scene.templ.size());
}

// The neutral reference of a head at the rig's origin pose: its head frame is the world's.
NeutralReference NeutralAt(const Eigen::Matrix3Xd& markers) {
  NeutralReference neutral;
  neutral.valid = true;
  neutral.in_head = markers;
  neutral.spread_mm = Eigen::VectorXd::Constant(markers.cols(), 0.1);
  neutral.frames = 30;
  return neutral;
}

// A wide-open jaw takes the chin further from its neutral place than a label swap would put a
// marker (the default head's chin sits 27 mm below the lower lip), and the lower lip of an open
// jaw lies where the chin rests. A track that moves on continuously goes as far as the jaw
// takes it; a marker missed for a frame is looked for where it was last seen, not at its
// neutral place, where another sticker now is.
TEST(MarkerTracker, AWideOpenJawKeepsTheChinAndTheLowerLipApart) {
  const Scene scene;
  MarkerTracker tracker(scene.rig, ColourPredicate::DefaultBlue(), scene.templ);
  const int chin = scene.templ.Index("chin");
  const int lip = scene.templ.Index("lower_lip");
  ASSERT_GE(chin, 0);
  ASSERT_GE(lip, 0);
  const Eigen::Matrix3Xd neutral = scene.Markers(0.0, Eigen::Vector3d::Zero());
  ASSERT_TRUE(tracker.Track(scene.Render(neutral, 0)).initialised);
  tracker.SetNeutral(NeutralAt(neutral));
  // The jaw opens over 30 frames (the chin 40 mm down, the lower lip 24 mm: 5 mm from the
  // chin's neutral place), is held, and both stickers are missed for a frame while it is held.
  const TrackerOptions defaults;
  bool beyond_gate = false;
  for (int f = 1; f <= 45; ++f) {
    const double a = std::min(1.0, f / 30.0);
    Eigen::Matrix3Xd x = neutral;
    x.col(chin) += Eigen::Vector3d(0.0, 40.0 * a, 4.0 * a);
    x.col(lip) += Eigen::Vector3d(0.0, 24.0 * a, 2.0 * a);
    beyond_gate = beyond_gate || (x.col(chin) - neutral.col(chin)).norm() > defaults.max_neutral_deviation_mm;
    const std::set<int> hidden = f == 36 ? std::set<int>{chin, lip} : std::set<int>{};
    const TrackingResult r = tracker.Track(scene.Render(x, static_cast<std::uint64_t>(f), hidden));
    SCOPED_TRACE(f);
    ASSERT_TRUE(r.initialised) << r.status;
    int tracked = 0;
    EXPECT_LT(WorstError(r, x, &tracked), kLabelTolMm) << "no marker on another's sticker";
    EXPECT_EQ(tracked, scene.templ.size() - static_cast<int>(hidden.size()));
  }
  EXPECT_TRUE(beyond_gate) << "the test must take the chin past the neutral gate";
}

TEST(MarkerTracker, RefusesGatesThatContradictEachOther) {
  TrackerOptions o;
  o.max_excursion_mm = o.max_neutral_deviation_mm - 1.0;
  EXPECT_THROW(o.Validate(), InputError);
  o = TrackerOptions{};
  o.max_face_speed_mm_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(o.Validate(), InputError);
  o = TrackerOptions{};
  o.rescue_lost_frames = -1;
  EXPECT_THROW(o.Validate(), InputError);
  EXPECT_NO_THROW(TrackerOptions{}.Validate());
}

}  // namespace
}  // namespace facecap
