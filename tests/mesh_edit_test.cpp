// Editing and picking geometry (muscle/mesh_edit.h): the ray cast against a mesh with a known
// answer (a cube, the nearest of two faces, a miss, a ray along a face, a ray that starts past
// the mesh), the default head's nose tip under a ray from the front, and muscle handles moved
// and read back.
#include "muscle/mesh_edit.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <random>
#include <vector>

#include "test_faces.h"

namespace facecap {
namespace {

// A unit cube [0, 1]³: 8 corners, 12 triangles.
void Cube(Eigen::Matrix3Xd* positions, std::vector<Eigen::Vector3i>* triangles) {
  positions->resize(3, 8);
  for (int i = 0; i < 8; ++i) positions->col(i) = Eigen::Vector3d(i & 1, (i >> 1) & 1, (i >> 2) & 1);
  *triangles = {{0, 1, 3}, {0, 3, 2}, {4, 6, 7}, {4, 7, 5}, {0, 4, 5}, {0, 5, 1},
                {2, 3, 7}, {2, 7, 6}, {0, 2, 6}, {0, 6, 4}, {1, 5, 7}, {1, 7, 3}};
}

TEST(MeshEdit, ARayHitsTheNearestFaceAtItsPoint) {
  Eigen::Matrix3Xd p;
  std::vector<Eigen::Vector3i> t;
  Cube(&p, &t);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> in(0.05, 0.95);
  for (int trial = 0; trial < 50; ++trial) {
    const double x = in(rng), y = in(rng);
    Eigen::Vector3d hit;
    int vertex = -1;
    // From above (z = 3) straight down: the top face z = 1 first, not the bottom one.
    ASSERT_TRUE(IntersectMesh(p, t, Eigen::Vector3d(x, y, 3.0), Eigen::Vector3d(0, 0, -1), &hit, &vertex));
    EXPECT_NEAR((hit - Eigen::Vector3d(x, y, 1.0)).norm(), 0.0, 1e-12);
    // The corner of the top face nearest the hit.
    const Eigen::Vector3d corner(std::round(x), std::round(y), 1.0);
    EXPECT_NEAR((p.col(vertex) - corner).norm(), 0.0, 1e-12) << x << " " << y;
    // A slanted ray through the cube's centre hits where the line first meets the surface.
    const Eigen::Vector3d d = Eigen::Vector3d(0.5, 0.5, 0.5) - Eigen::Vector3d(x, y, 3.0);
    ASSERT_TRUE(IntersectMesh(p, t, Eigen::Vector3d(x, y, 3.0), d, &hit, nullptr));
    EXPECT_NEAR(hit.z(), 1.0, 1e-12);
  }
}

TEST(MeshEdit, MissesParallelRaysAndRaysPointingAway) {
  Eigen::Matrix3Xd p;
  std::vector<Eigen::Vector3i> t;
  Cube(&p, &t);
  Eigen::Vector3d hit(7, 7, 7);
  int vertex = 42;
  EXPECT_FALSE(IntersectMesh(p, t, Eigen::Vector3d(2, 2, 3), Eigen::Vector3d(0, 0, -1), &hit, &vertex));     // beside
  EXPECT_FALSE(IntersectMesh(p, t, Eigen::Vector3d(0.5, 0.5, 3), Eigen::Vector3d(0, 0, 1), &hit, &vertex));  // away
  EXPECT_FALSE(IntersectMesh(p, t, Eigen::Vector3d(0.5, 0.5, 1.5), Eigen::Vector3d(1, 0, 0), &hit, &vertex));
  EXPECT_EQ(hit, Eigen::Vector3d(7, 7, 7)) << "a miss leaves the outputs as they were";
  EXPECT_EQ(vertex, 42);
  // From inside, the ray meets the far face.
  ASSERT_TRUE(IntersectMesh(p, t, Eigen::Vector3d(0.5, 0.5, 0.5), Eigen::Vector3d(0, 0, 1), &hit, nullptr));
  EXPECT_NEAR(hit.z(), 1.0, 1e-12);
  // An empty mesh is missed.
  EXPECT_FALSE(
      IntersectMesh(Eigen::Matrix3Xd(3, 0), {}, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 1), &hit, nullptr));
}

TEST(MeshEdit, ARayFromTheFrontFindsTheDefaultHeadsNoseTip) {
  const LoadedFace f = LoadTestFace("default");
  const Eigen::Matrix3Xd& p = f.face.neutral;
  // The nose tip: the skin's frontmost vertex near the middle.
  int tip = 0;
  for (Eigen::Index v = 0; v < p.cols(); ++v) {
    if (std::abs(p(0, v)) < 1.0 && p(2, v) > p(2, tip)) tip = static_cast<int>(v);
  }
  Eigen::Vector3d hit;
  int vertex = -1;
  const Eigen::Vector3d from(p(0, tip), p(1, tip), p(2, tip) + 500.0);
  ASSERT_TRUE(IntersectMesh(p, f.face.triangles, from, Eigen::Vector3d(0, 0, -1), &hit, &vertex));
  EXPECT_NEAR(hit.z(), p(2, tip), 0.5);
  EXPECT_EQ(vertex, tip);
}

TEST(MeshEdit, HandlesMoveTheMuscleAndReadBack) {
  Muscle linear;
  linear.type = MuscleType::kLinear;
  linear.origin = Eigen::Vector3d(1, 2, 3);
  linear.insertion = Eigen::Vector3d(4, 5, 6);
  ASSERT_EQ(MuscleHandles(linear).size(), 2u);
  MoveMuscleHandle(&linear, 1, Eigen::Vector3d(7, 8, 9));
  EXPECT_EQ(MuscleHandles(linear)[1], Eigen::Vector3d(7, 8, 9));
  EXPECT_EQ(MuscleHandles(linear)[0], Eigen::Vector3d(1, 2, 3));

  Muscle sphincter;
  sphincter.type = MuscleType::kEllipsoid;
  sphincter.centre = Eigen::Vector3d(0, 0, 0);
  sphincter.semi_axes = Eigen::Vector3d(3, 2, 1);
  sphincter.axes = Eigen::Matrix3d::Identity();
  ASSERT_EQ(MuscleHandles(sphincter).size(), 4u);
  EXPECT_EQ(MuscleHandles(sphincter)[2], Eigen::Vector3d(0, 2, 0));
  // Dragging the u tip sets that semi-axis to the tip's distance along u; off the axis, only its
  // projection counts; dragged onto the centre it stays at 1 % of the others' mean.
  MoveMuscleHandle(&sphincter, 1, Eigen::Vector3d(5, 4, 0));
  EXPECT_DOUBLE_EQ(sphincter.semi_axes[0], 5.0);
  MoveMuscleHandle(&sphincter, 1, Eigen::Vector3d(0, 0, 0));
  EXPECT_GT(sphincter.semi_axes[0], 0.0);
  MoveMuscleHandle(&sphincter, 0, Eigen::Vector3d(1, 1, 1));
  EXPECT_EQ(MuscleHandles(sphincter)[0], Eigen::Vector3d(1, 1, 1));
}

}  // namespace
}  // namespace facecap
