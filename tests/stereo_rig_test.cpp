// The stereo rig's calibration file (tracking/stereo_rig.h): its YAML round trip and bad files.
#include <gtest/gtest.h>

#include <fstream>

#include "test_faces.h"
#include "test_rigs.h"
#include "tracking/stereo_rig.h"
#include "util/error.h"

namespace facecap {
namespace {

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

}  // namespace
}  // namespace facecap
