// The head frame (tracking/head_frame.h): the paper's frame, the rigid fit and the robust fit.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "tracking/head_frame.h"

namespace facecap {
namespace {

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

}  // namespace
}  // namespace facecap
