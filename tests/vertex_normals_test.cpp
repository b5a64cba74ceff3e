// Vertex normals at a few vertices (muscle/deformer.h) against the full computation.
#include <gtest/gtest.h>

#include <vector>

#include "muscle/deformer.h"
#include "test_faces.h"

namespace facecap {
namespace {

TEST(VertexNormals, AtAFewVerticesTheyEqualTheFullComputationAndLeaveTheRest) {
  const LoadedFace loaded = LoadTestFace("default");
  const FaceModel& face = loaded.face;
  FaceDeformer deformer(&face);
  Eigen::VectorXd dofs = face.NeutralDofs();
  dofs[0] = 0.8 * face.Dofs()[0].max;
  dofs[face.JawDof()] = 0.3;
  Eigen::Matrix3Xd positions;
  deformer.Deform(dofs, &positions);
  Eigen::Matrix3Xd full;
  ComputeVertexNormals(positions, face.triangles, &full);
  const VertexTriangles around = BuildVertexTriangles(face.VertexCount(), face.triangles);
  ASSERT_EQ(around.start.size(), static_cast<size_t>(face.VertexCount()) + 1);
  EXPECT_EQ(around.triangles.size(), 3 * face.triangles.size());
  std::vector<int> some;
  for (int v = 3; v < face.VertexCount(); v += 41) some.push_back(v);
  Eigen::Matrix3Xd partial = Eigen::Matrix3Xd::Constant(3, face.VertexCount(), 7.0);
  ComputeVertexNormalsAt(positions, face.triangles, around, some, &partial);
  std::vector<bool> listed(face.VertexCount(), false);
  for (int v : some) listed[v] = true;
  for (int v = 0; v < face.VertexCount(); ++v) {
    if (listed[v]) {
      EXPECT_LT((partial.col(v) - full.col(v)).norm(), 1e-12) << "vertex " << v;
    } else {
      ASSERT_EQ(partial.col(v), Eigen::Vector3d::Constant(7.0)) << "vertex " << v << " was not asked for";
    }
  }
  // A wrongly shaped matrix is zeroed first.
  Eigen::Matrix3Xd empty;
  ComputeVertexNormalsAt(positions, face.triangles, around, {some[0]}, &empty);
  ASSERT_EQ(empty.cols(), face.VertexCount());
  EXPECT_LT((empty.col(some[0]) - full.col(some[0])).norm(), 1e-12);
  EXPECT_EQ(empty.col(some[1]), Eigen::Vector3d::Zero());
}

}  // namespace
}  // namespace facecap
