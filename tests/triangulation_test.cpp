// Triangulation (tracking/triangulation.h): a round trip through projection, noise, parallel rays.
#include <gtest/gtest.h>

#include <random>

#include "test_rigs.h"
#include "tracking/stereo_rig.h"
#include "tracking/triangulation.h"

namespace facecap {
namespace {

constexpr double kPointTol = 1e-6;  // mm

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

}  // namespace
}  // namespace facecap
