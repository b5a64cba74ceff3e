// The synthetic stereo rig (synth/stereo_rig.h): the default, projection as OpenCV's, bad options.
#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <vector>

#include "synth/stereo_rig.h"
#include "util/error.h"

namespace facecap {
namespace {

constexpr double kGeomTol = 1e-9;
constexpr double kPixelTol = 1e-6;

TEST(SynthRig, PaperDefaultIsVertical150mm) {
  const VirtualStereoRig rig = MakeStereoRig();
  EXPECT_NEAR(rig.Baseline(), 150.0, kGeomTol);
  EXPECT_TRUE(rig.left.cam_from_world.isApprox(Eigen::Isometry3d::Identity()));
  // The right camera is below the left (world y down).
  EXPECT_NEAR(rig.right.CentreInWorld().y(), 150.0, kGeomTol);
  EXPECT_EQ(rig.left.width, 640);
  EXPECT_EQ(rig.left.height, 480);
  EXPECT_DOUBLE_EQ(rig.left.k(0, 0), 770.0);
}

TEST(SynthRig, ProjectionMatchesTheCalibrationAndOpenCv) {
  // One camera model: the virtual camera projects as its calibration does (facecap's pixels)
  // and as OpenCV does with K (OpenCV's pixels, half a pixel less).
  StereoRigOptions o;
  o.vertical = false;
  o.converge_mm = 1000.0;
  for (const VirtualStereoRig& rig : {MakeStereoRig(), MakeStereoRig(o)}) {
    const StereoRig calibration = CalibrationOf(rig);
    for (const PinholeCamera* cam : {&rig.left, &rig.right}) {
      const std::vector<cv::Point3d> points = {{10, -20, 900}, {-60, 90, 1100}, {0, 75, 1000}};
      cv::Mat rvec, k(3, 3, CV_64F), dist = cv::Mat::zeros(5, 1, CV_64F);
      cv::Mat rmat(3, 3, CV_64F), tvec(3, 1, CV_64F);
      for (int r = 0; r < 3; ++r) {
        tvec.at<double>(r) = cam->cam_from_world.translation()[r];
        for (int c = 0; c < 3; ++c) {
          rmat.at<double>(r, c) = cam->cam_from_world.linear()(r, c);
          k.at<double>(r, c) = cam->k(r, c);
        }
      }
      cv::Rodrigues(rmat, rvec);
      std::vector<cv::Point2d> cv_uv;
      cv::projectPoints(points, rvec, tvec, k, dist, cv_uv);
      for (size_t i = 0; i < points.size(); ++i) {
        const Eigen::Vector3d x(points[i].x, points[i].y, points[i].z);
        const Eigen::Vector2d uv = cam->ProjectFromWorld(x);
        const Eigen::Vector2d calibrated = cam == &rig.left ? calibration.ProjectLeft(x) : calibration.ProjectRight(x);
        EXPECT_NEAR((uv - calibrated).norm(), 0.0, kPixelTol);
        EXPECT_NEAR(uv.x() - 0.5, cv_uv[i].x, kPixelTol);
        EXPECT_NEAR(uv.y() - 0.5, cv_uv[i].y, kPixelTol);
        EXPECT_NEAR((cam->PinholeRay(uv) - cam->cam_from_world * x / (cam->cam_from_world * x).z()).norm(), 0.0, 1e-12);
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
  // The image's centre: (320, 240) in facecap's pixels of a 640 × 480 image.
  EXPECT_NEAR((rig.left.ProjectFromWorld(target) - Eigen::Vector2d(320.0, 240.0)).norm(), 0.0, 1e-6);
  EXPECT_NEAR((rig.right.ProjectFromWorld(target) - Eigen::Vector2d(320.0, 240.0)).norm(), 0.0, 1e-6);
}

TEST(SynthRig, RejectsBadOptions) {
  StereoRigOptions o;
  o.width = 641;
  EXPECT_THROW(MakeStereoRig(o), InputError);
  o = {};
  o.baseline_mm = 0.0;
  EXPECT_THROW(MakeStereoRig(o), InputError);
}

}  // namespace
}  // namespace facecap
