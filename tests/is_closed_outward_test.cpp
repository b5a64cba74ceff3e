// Tests of IsClosedOutward (muscle/face_model.h): back-face culling is safe only on closed, outward-wound meshes.
#include "muscle/deformer.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <numbers>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "muscle/face_io.h"
#include "muscle/geoface.h"
#include "test_faces.h"
#include "util/error.h"

namespace facecap {
namespace {

// ---------------------------------------------------------------------------------------------
// Back-face culling is safe only on closed, outward-wound meshes.

struct Cube {
  Eigen::Matrix3Xd positions{3, 8};
  std::vector<Eigen::Vector3i> triangles;
  Cube() {
    for (int i = 0; i < 8; ++i) positions.col(i) = Eigen::Vector3d(i & 1, (i >> 1) & 1, (i >> 2) & 1);
    // Six quads, each wound counter-clockwise seen from outside.
    const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& q : quads) {
      triangles.emplace_back(q[0], q[1], q[2]);
      triangles.emplace_back(q[0], q[2], q[3]);
    }
  }
};

TEST(IsClosedOutward, AClosedOutwardCubeIsAndItsBrokenVariantsAreNot) {
  const Cube cube;
  EXPECT_TRUE(IsClosedOutward(cube.positions, cube.triangles));
  // Moved off the origin it still encloses a positive volume.
  const Eigen::Matrix3Xd moved = cube.positions.colwise() + Eigen::Vector3d(-5.0, 3.0, 2.0);
  EXPECT_TRUE(IsClosedOutward(moved, cube.triangles));

  std::vector<Eigen::Vector3i> inward = cube.triangles;
  for (Eigen::Vector3i& t : inward) std::swap(t[1], t[2]);
  EXPECT_FALSE(IsClosedOutward(cube.positions, inward)) << "wound inward";

  std::vector<Eigen::Vector3i> open = cube.triangles;
  open.pop_back();
  open.pop_back();
  EXPECT_FALSE(IsClosedOutward(cube.positions, open)) << "a missing side";

  std::vector<Eigen::Vector3i> one_flipped = cube.triangles;
  std::swap(one_flipped[3][1], one_flipped[3][2]);
  EXPECT_FALSE(IsClosedOutward(cube.positions, one_flipped)) << "one triangle wound the other way";

  EXPECT_FALSE(IsClosedOutward(cube.positions, {})) << "no triangles";
  std::vector<Eigen::Vector3i> bad_index = cube.triangles;
  bad_index[0][0] = 8;
  EXPECT_FALSE(IsClosedOutward(cube.positions, bad_index)) << "an index past the vertices";
}

TEST(IsClosedOutward, TheDefaultHeadIsClosedAndOutward) {
  const CachedFace& c = GetFace("default");
  ASSERT_TRUE(c.loaded) << c.error;
  EXPECT_TRUE(IsClosedOutward(c.loaded->face.neutral, c.loaded->face.triangles));
  const FaceModel fine = SubdivideFace(c.loaded->face, 1);
  EXPECT_TRUE(IsClosedOutward(fine.neutral, fine.triangles));
}

}  // namespace
}  // namespace facecap
