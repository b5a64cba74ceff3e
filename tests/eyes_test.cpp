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
// GeoFace's eyes sit behind an open 13-vertex rim standing 5–8 mm in front of the eyeball; the
// rim's top and bottom are its lid margins (muscles.json), and a blink closes the rim over the
// pupil as the default head's lids close.
TEST(Eyes, GeoFacesRimClosesOverThePupil) {
  ASSERT_TRUE(HaveGeoFaceData());
  const LoadedFace loaded = LoadTestFace("geoface");
  const FaceModel& face = loaded.face;
  ASSERT_TRUE(face.HasLids());
  EXPECT_EQ(face.DofCount(), 26);
  const FaceDeformer deformer(&face);
  for (int e = 0; e < static_cast<int>(face.rig.eyes.size()); ++e) {
    EXPECT_GE(face.LidDof(e), 0);
    EXPECT_GT(OpenPupilUpperShare(deformer, e, 0.0, 0.0), 0.97) << "open: the rim clear of the pupil";
    EXPECT_LT(OpenPupilUpperShare(deformer, e, 0.0, 0.0, 0.5), 0.8) << "half shut: the lid over the pupil's top";
    EXPECT_EQ(OpenPupilUpperShare(deformer, e, 0.0, 0.0, 1.0), 0.0) << "shut";
  }
  // The lids reach neither the brow nor the eye-corner stickers, shut or following the gaze.
  for (const double pitch : {face.rig.gaze.pitch_min_rad, 0.0, face.rig.gaze.pitch_max_rad}) {
    Eigen::VectorXd dofs = face.NeutralDofs();
    dofs[face.LidDof(0)] = dofs[face.LidDof(1)] = 1.0;
    dofs[face.GazePitchDof()] = pitch;
    Eigen::Matrix3Xd p;
    deformer.Deform(dofs, &p);
    for (const MarkerSpec& m : face.rig.markers) {
      EXPECT_EQ((p.col(m.vertex) - face.neutral.col(m.vertex)).norm(), 0.0) << m.name << " at pitch " << pitch;
    }
  }
}

// With no skin in front of the eye, what shows of the pupil's upper half is its foreshortening
// alone: cos of the angle between the gaze and the camera's axis.
TEST(OpenPupilUpperShare, WithoutSkinItIsTheForeshortening) {
  LoadedFace loaded = LoadTestFace("default");
  FaceModel& face = loaded.face;
  face.triangles.clear();
  const FaceDeformer deformer(&face);
  for (const double yaw : {-0.5, -0.2, 0.0, 0.3}) {
    for (const double pitch : {-0.3, 0.0, 0.25}) {
      const double share = OpenPupilUpperShare(deformer, 0, yaw, pitch);
      EXPECT_NEAR(share, std::cos(yaw) * std::cos(pitch), 1e-12) << yaw << ", " << pitch;
    }
  }
}

// The default head's lids (method.md §3): the pupil shows whole looking ahead; looking up and
// toward the nose, the pupil in the opening's inner corner, the upper lid's arch comes over it
// (the glance the eye tracker read half shut); looking up and outward it does not; the two eyes
// mirror each other.
TEST(OpenPupilUpperShare, TheLidsArchHidesThePupilLookingUpTowardTheNose) {
  const LoadedFace loaded = LoadTestFace("default");
  const FaceModel& face = loaded.face;
  const FaceDeformer deformer(&face);
  ASSERT_EQ(face.rig.eyes.size(), 2u);
  const int left = face.rig.eyes[0].centre.x() < face.rig.eyes[1].centre.x() ? 0 : 1;  // at −x
  const int right = 1 - left;
  for (int e = 0; e < 2; ++e) {
    EXPECT_GT(OpenPupilUpperShare(deformer, e, 0.0, 0.0), 0.97) << e;
    EXPECT_EQ(OpenPupilUpperShare(deformer, e, 0.0, 0.0, 1.0), 0.0) << e << ": a shut lid hides the pupil";
  }
  // Yaw > 0 turns the eyes toward +x: the −x eye toward the nose.
  const double inner = OpenPupilUpperShare(deformer, left, 0.3, 0.2);
  const double outer = OpenPupilUpperShare(deformer, left, -0.3, 0.2);
  EXPECT_LT(inner, 0.7);
  EXPECT_GT(outer, 0.85);
  std::vector<double> yaws, pitches;
  for (int i = 0; i <= 8; ++i) yaws.push_back(-0.6 + 0.15 * i);
  for (int i = 0; i <= 4; ++i) pitches.push_back(-0.4 + 0.2 * i);
  const std::vector<double> l = OpenPupilUpperShares(deformer, left, yaws, pitches);
  const std::vector<double> r = OpenPupilUpperShares(deformer, right, yaws, pitches);
  ASSERT_EQ(l.size(), yaws.size() * pitches.size());
  for (size_t p = 0; p < pitches.size(); ++p) {
    for (size_t y = 0; y < yaws.size(); ++y) {
      const double share = l[p * yaws.size() + y];
      EXPECT_DOUBLE_EQ(share, OpenPupilUpperShare(deformer, left, yaws[y], pitches[p]));
      EXPECT_GE(share, 0.0);
      EXPECT_LE(share, 1.0);
      EXPECT_NEAR(share, r[p * yaws.size() + (yaws.size() - 1 - y)], 0.05)
          << "mirrored at " << yaws[y] << ", " << pitches[p];
    }
  }
}

}  // namespace
}  // namespace facecap
