// A synthetic performer whose face is not the solver's (synth/performer_variation.h): drawn
// deterministically, saved and read back, its face other than the solver's while its truth keeps
// the intended DOFs; processed by the camera pipeline with and without the performer fitted from
// the session.
#include "synth/performer_variation.h"

#include <gtest/gtest.h>

#include "pipeline/offline.h"
#include "synth/performer.h"
#include "synth/synth_session.h"
#include "test_faces.h"
#include "util/error.h"

namespace facecap {
namespace {

TEST(SynthPerformer, RandomIsDeterministicAndRoundTrips) {
  const LoadedFace face = LoadFace("default");
  const PerformerVariation a = PerformerVariation::Random(face.face, 3), b = PerformerVariation::Random(face.face, 3);
  const PerformerVariation c = PerformerVariation::Random(face.face, 4);
  EXPECT_EQ(a.ToJson(), b.ToJson());
  EXPECT_NE(a.ToJson(), c.ToJson());
  ASSERT_EQ(a.muscles.size(), face.face.rig.muscles.size());
  for (const auto& m : a.muscles) {
    EXPECT_GE(m.strength, 0.5);
    EXPECT_LE(m.strength, 1.5);
    EXPECT_GE(m.offset_mm.norm(), 1.0 - 1e-9);
    EXPECT_LE(m.offset_mm.norm(), 4.0 + 1e-9);
  }
  const auto path = TestTempDir() / "synth_performer.json";
  a.Save(path);
  EXPECT_EQ(PerformerVariation::Load(path).ToJson(), a.ToJson());
  EXPECT_THROW(
      PerformerVariation::FromJson(R"({"format": "facecap.synth_performer", "version": 1, "scale": [3, 1, 1]})", "x"),
      InputError);
  PerformerVariation unknown = a;
  unknown.muscles[0].name = "no_such_muscle";
  EXPECT_THROW(unknown.Apply(face.face), InputError);
}

TEST(SynthPerformer, ItsFaceIsNotTheSolversAndItsSkinMovesWithTheExpression) {
  const LoadedFace face = LoadFace("default");
  const PerformerVariation v = PerformerVariation::Random(face.face, 5);
  const FaceModel own = v.Apply(face.face);
  // Other proportions: the neutral markers sit millimetres from the solver's.
  double worst = 0.0;
  for (const MarkerSpec& m : face.face.rig.markers) {
    worst =
        std::max(worst, (own.neutral.col(m.vertex) - face.face.neutral.col(m.vertex)).norm() * face.face.mm_per_unit);
  }
  EXPECT_GT(worst, 1.0);
  // The strengths scale the intended DOFs; the skin bumps are still at rest and move at an apex.
  const int zyg = face.face.DofIndex("zygomatic_major_L");
  Eigen::VectorXd dofs = face.face.NeutralDofs();
  Eigen::Matrix3Xd rest = own.neutral;
  v.AddSkinMotion(own, dofs, &rest);
  EXPECT_EQ((rest - own.neutral).cwiseAbs().maxCoeff(), 0.0);
  for (const std::string& name : face.face.DofNames()) {
    const int k = face.face.DofIndex(name);
    if (k <= face.face.JawDof()) dofs[k] = 0.5 * face.face.Dofs()[k].max;
  }
  EXPECT_NEAR(v.DrivenDofs(face.face, dofs)[zyg], dofs[zyg] * v.muscles[zyg].strength, 1e-12);
  Eigen::Matrix3Xd moved = own.neutral;
  v.AddSkinMotion(own, dofs, &moved);
  const double most = (moved - own.neutral).colwise().norm().maxCoeff() * face.face.mm_per_unit;
  EXPECT_GT(most, 0.2);
  EXPECT_LT(most, 6.0);
}

// A 5-s smile of a random performer with noise and head motion, processed by the default face.
TEST(SynthPerformer, TheCameraPipelineSolvesAFaceItDidNotMake) {
  const auto tmp = TestTempDir();
  const LoadedFace face = LoadFace("default");
  SynthOptions o;
  o.noise_sigma = 2.0;
  o.head_motion.enabled = true;
  o.seed = 2;
  o.performer = std::make_shared<const PerformerVariation>(PerformerVariation::Random(face.face, 2));
  SyntheticPerformer performer(&face.face, PerformanceByName(face, "happiness"), o);
  SynthSessionOptions so;
  so.frames = 150;
  so.face_spec = "default";
  so.performance_name = "happiness";
  WriteSynthSession(performer, so, tmp / "session");

  ProcessOptions plain_options;
  plain_options.calibrate = false;
  const ProcessSummary plain = ProcessSession(tmp / "session", tmp / "plain", plain_options);
  const ProcessSummary fitted = ProcessSession(tmp / "session", tmp / "fitted", ProcessOptions{});
  ASSERT_TRUE(plain.has_truth);
  EXPECT_GE(plain.tracked_fraction, 0.995);
  EXPECT_EQ(plain.expression_accuracy, 1.0) << "the smile's apex is a smile";
  EXPECT_LE(plain.solved_marker_rmse_mm, 1.5);
  EXPECT_EQ(plain.performer["from"], "none");
  // The strong zygomatic of this performer drives the face's against its bound; fitted from the
  // session, the performer's gain takes it off.
  EXPECT_GT(plain.pinned.fraction, 0.1);
  EXPECT_EQ(fitted.performer["from"], "fitted from the session");
  EXPECT_LT(fitted.pinned.fraction, 0.5 * plain.pinned.fraction);
  EXPECT_LE(fitted.solved_marker_rmse_mm, 1.5);
  EXPECT_TRUE(std::filesystem::exists(tmp / "fitted" / "performer.json"));
}

}  // namespace
}  // namespace facecap
