// Personalised faces (muscle/personalise.h): the generic face mapped onto a subject's landmarks.
#include "muscle/personalise.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "muscle/deformer.h"
#include "test_faces.h"
#include "util/error.h"

namespace facecap {
namespace {

TEST(Personalise, MapsTheGenericFaceOntoSubjectLandmarks) {
  const LoadedFace loaded = LoadTestFace("default");
  const FaceModel& face = loaded.face;
  std::vector<std::string> names;
  for (const auto& [name, v] : face.landmarks) names.push_back(name);
  const std::vector<int> vertices = ResolveLandmarkNames(face, names);
  // A subject 8 % wider, 5 % taller, turned and moved: an affine map the RBF must reproduce.
  Eigen::Affine3d subject_from_model = Eigen::Affine3d::Identity();
  subject_from_model.linear() = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()).toRotationMatrix() *
                                Eigen::Vector3d(1.08, 1.05, 1.0).asDiagonal();
  subject_from_model.translation() = Eigen::Vector3d(5, -3, 12);
  Eigen::Matrix3Xd subject(3, static_cast<Eigen::Index>(vertices.size()));
  for (size_t i = 0; i < vertices.size(); ++i) {
    subject.col(static_cast<Eigen::Index>(i)) = subject_from_model * Eigen::Vector3d(face.neutral.col(vertices[i]));
  }
  PersonaliseSummary s;
  const FaceModel mine = PersonaliseFace(face, vertices, subject, "mm", 1.0, {}, &s);
  EXPECT_EQ(mine.VertexCount(), face.VertexCount());
  EXPECT_EQ(mine.triangles, face.triangles) << "topology is kept";
  const Eigen::Matrix3Xd expected = subject_from_model * face.neutral;
  EXPECT_LT((mine.neutral - expected).cwiseAbs().maxCoeff(), 1e-6);
  for (size_t m = 0; m < face.rig.muscles.size(); ++m) {
    const Muscle& a = face.rig.muscles[m];
    const Muscle& b = mine.rig.muscles[m];
    EXPECT_LT((b.AnchorPoint() - subject_from_model * a.AnchorPoint()).norm(), 1e-6) << a.name;
  }
  EXPECT_LT((mine.rig.eyes[0].centre - subject_from_model * face.rig.eyes[0].centre).norm(), 1e-6);
  EXPECT_NEAR(s.mean_scale, std::cbrt(1.08 * 1.05), 1e-6);
  // The personalised face still deforms and every expression still moves it.
  FaceDeformer deformer(&mine);
  Eigen::Matrix3Xd p;
  deformer.Deform(loaded.presets.dofs[loaded.presets.Index("surprise")], &p);
  EXPECT_TRUE(p.allFinite());
  EXPECT_GT((p - mine.neutral).colwise().norm().maxCoeff(), 1.0);
  EXPECT_THROW(ResolveLandmarkNames(face, {"no_such_landmark"}), InputError);
}

}  // namespace
}  // namespace facecap
