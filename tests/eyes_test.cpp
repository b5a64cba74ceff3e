// The eyeball meshes (muscle/eyes.h): closed and wound outward; the lids' DOFs (face_model.h):
// their place after the gaze, names, bounds and clamping (their motion: deformer_test.cpp).
#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

#include "muscle/deformer.h"
#include "muscle/eyes.h"
#include "test_faces.h"

namespace facecap {
namespace {

// The viewport culls the eyeballs' back faces on the strength of this.
TEST(Eyes, EyeballMeshesAreClosedAndWoundOutward) {
  const LoadedFace loaded = LoadTestFace("default");
  ASSERT_FALSE(loaded.face.rig.eyes.empty());
  for (const EyeSpec& spec : loaded.face.rig.eyes) {
    const EyeMesh mesh = MakeEyeMesh(spec);
    EXPECT_TRUE(IsClosedOutward(mesh.positions, mesh.triangles)) << spec.name;
    EyeMesh inside_out = mesh;
    for (Eigen::Vector3i& t : inside_out.triangles) std::swap(t[1], t[2]);
    EXPECT_FALSE(IsClosedOutward(inside_out.positions, inside_out.triangles)) << spec.name;
  }
}

TEST(Eyes, TheDefaultHeadHasABlinkPerEyeAfterTheGaze) {
  const LoadedFace loaded = LoadTestFace("default");
  const FaceModel& face = loaded.face;
  ASSERT_EQ(face.rig.eyes.size(), 2u);
  ASSERT_TRUE(face.HasLids());
  EXPECT_EQ(face.LidCount(), 2);
  const int muscles = static_cast<int>(face.rig.muscles.size());
  EXPECT_EQ(muscles, 21);
  EXPECT_EQ(face.DofCount(), muscles + 5);  // jaw, gaze yaw and pitch, blink_L, blink_R
  EXPECT_EQ(face.rig.eyes[0].name, "left");
  EXPECT_EQ(face.LidDof(0), face.GazePitchDof() + 1);
  EXPECT_EQ(face.LidDof(1), face.GazePitchDof() + 2);
  EXPECT_EQ(face.LidDof(2), -1);
  EXPECT_EQ(face.LidDof(-1), -1);
  EXPECT_EQ(face.DofIndex("blink_L"), face.LidDof(0));
  EXPECT_EQ(face.DofIndex("blink_R"), face.LidDof(1));
  const std::vector<std::string> names = face.DofNames();
  ASSERT_EQ(static_cast<int>(names.size()), face.DofCount());
  EXPECT_EQ(std::vector<std::string>(names.end() - 5, names.end()),
            (std::vector<std::string>{"jaw", "gaze_yaw", "gaze_pitch", "blink_L", "blink_R"}));
  const std::vector<Dof> dofs = face.Dofs();
  for (int e = 0; e < 2; ++e) {
    const Dof& d = dofs[static_cast<size_t>(face.LidDof(e))];
    EXPECT_EQ(d.type, DofType::kLid);
    EXPECT_EQ(DofTypeName(d.type), "lid");
    EXPECT_EQ(d.min, 0.0);
    EXPECT_EQ(d.max, 1.0);
  }
  // Open at rest; clamped into [0, 1].
  const Eigen::VectorXd rest = face.NeutralDofs();
  EXPECT_EQ(rest[face.LidDof(0)], 0.0);
  EXPECT_EQ(rest[face.LidDof(1)], 0.0);
  Eigen::VectorXd x = rest;
  x[face.LidDof(0)] = 1.7;
  x[face.LidDof(1)] = -0.2;
  const Eigen::VectorXd clamped = face.ClampDofs(x);
  EXPECT_EQ(clamped[face.LidDof(0)], 1.0);
  EXPECT_EQ(clamped[face.LidDof(1)], 0.0);
  x[face.LidDof(1)] = 0.4;
  EXPECT_EQ(face.ClampDofs(x)[face.LidDof(1)], 0.4);
}

TEST(Eyes, LidDofNames) {
  EXPECT_EQ(LidDofName("left"), "blink_L");
  EXPECT_EQ(LidDofName("right"), "blink_R");
  EXPECT_EQ(LidDofName("cyclops"), "blink_cyclops");
}

TEST(Eyes, OnlyEyesWithALidGetABlink) {
  LoadedFace loaded = LoadTestFace("default");
  FaceModel& face = loaded.face;
  const int gaze_pitch = face.GazePitchDof();
  face.rig.eyes[0].lid = EyeLidSpec{};  // the left eye without a lid
  EXPECT_EQ(face.LidCount(), 1);
  EXPECT_EQ(face.LidDof(0), -1);
  EXPECT_EQ(face.LidDof(1), gaze_pitch + 1);
  EXPECT_EQ(face.DofIndex("blink_L"), -1);
  EXPECT_EQ(face.DofIndex("blink_R"), gaze_pitch + 1);
  EXPECT_EQ(face.DofNames().back(), "blink_R");
  face.rig.eyes[1].lid = EyeLidSpec{};
  EXPECT_FALSE(face.HasLids());
  EXPECT_EQ(face.DofCount(), gaze_pitch + 1);
}

TEST(Eyes, AMuscleMayNotTakeABlinksName) {
  LoadedFace loaded = LoadTestFace("default");
  MuscleRig rig = loaded.face.rig;
  rig.muscles[0].name = "blink_R";
  try {
    rig.Validate(loaded.face.VertexCount());
    ADD_FAILURE() << "a muscle named blink_R was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("reserved"), std::string::npos) << e.what();
  }
}

// GeoFace's mesh has an opening around each eye but no lid margin near the eyeball (its nearest
// vertices are 15 mm from the eye centre): no lid, so its DOFs are the muscles, jaw and gaze.
TEST(Eyes, GeoFaceHasNoLids) {
  ASSERT_TRUE(HaveGeoFaceData());
  const LoadedFace loaded = LoadTestFace("geoface");
  EXPECT_FALSE(loaded.face.HasLids());
  EXPECT_EQ(loaded.face.DofCount(), 24);
  for (int e = 0; e < static_cast<int>(loaded.face.rig.eyes.size()); ++e) EXPECT_EQ(loaded.face.LidDof(e), -1);
}

}  // namespace
}  // namespace facecap
