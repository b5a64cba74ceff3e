// The reduced skin the viewport draws on software OpenGL (muscle/simplify.h).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <set>
#include <utility>

#include "muscle/deformer.h"
#include "muscle/simplify.h"
#include "test_faces.h"
#include "util/error.h"

namespace facecap {
namespace {

// Closest point to p on triangle abc (Ericson, Real-Time Collision Detection §5.1.5).
Eigen::Vector3d ClosestOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                  const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

double DistanceToMesh(const Eigen::Vector3d& p, const Eigen::Matrix3Xd& positions,
                      const std::vector<Eigen::Vector3i>& triangles) {
  double best = 1e300;
  for (const Eigen::Vector3i& t : triangles) {
    best = std::min(best,
                    (p - ClosestOnTriangle(p, positions.col(t[0]), positions.col(t[1]), positions.col(t[2]))).norm());
  }
  return best;
}

TEST(Simplify, TheDefaultHeadKeepsItsVerticesItsShapeAndStaysClosed) {
  const LoadedFace loaded = LoadTestFace("default");
  const FaceModel& face = loaded.face;
  ASSERT_GT(face.TriangleCount(), 20000);
  const auto start = std::chrono::steady_clock::now();
  std::vector<int> markers;
  for (const MarkerSpec& mk : face.rig.markers) markers.push_back(mk.vertex);
  ASSERT_GE(markers.size(), 10u);
  const DisplayMesh reduced = SimplifyForDisplay(face.neutral, face.triangles, 7000, markers);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  const int n = static_cast<int>(reduced.vertices.size());
  EXPECT_LE(reduced.triangles.size(), 7000u);
  EXPECT_GE(reduced.triangles.size(), 6000u) << "the decimater stopped far above the target";
  EXPECT_LT(n, face.VertexCount() / 2);
  // Kept vertices: ascending, inside the mesh, each used by a triangle.
  EXPECT_TRUE(std::is_sorted(reduced.vertices.begin(), reduced.vertices.end()));
  EXPECT_EQ(std::set<int>(reduced.vertices.begin(), reduced.vertices.end()).size(), reduced.vertices.size());
  EXPECT_GE(reduced.vertices.front(), 0);
  EXPECT_LT(reduced.vertices.back(), face.VertexCount());
  std::vector<int> used(n, 0);
  for (const Eigen::Vector3i& t : reduced.triangles) {
    ASSERT_GE(t.minCoeff(), 0);
    ASSERT_LT(t.maxCoeff(), n);
    EXPECT_TRUE(t[0] != t[1] && t[1] != t[2] && t[0] != t[2]);
    for (int k = 0; k < 3; ++k) ++used[t[k]];
  }
  EXPECT_EQ(std::count(used.begin(), used.end(), 0), 0);
  // The vertices asked to be kept are.
  for (const int v : markers) {
    EXPECT_TRUE(std::binary_search(reduced.vertices.begin(), reduced.vertices.end(), v)) << "marker vertex " << v;
  }
  // The kept positions are the full mesh's own, so the deformed face is drawn by picking columns.
  const Eigen::Matrix3Xd kept = face.neutral(Eigen::all, reduced.vertices);
  // Closed and wound outward, as the full head is: back faces may still be culled.
  ASSERT_TRUE(IsClosedOutward(face.neutral, face.triangles));
  EXPECT_TRUE(IsClosedOutward(kept, reduced.triangles));
  // Every 5th removed vertex lies close to the reduced surface (the head is ~250 mm tall).
  double worst = 0.0, sum = 0.0;
  int count = 0;
  std::vector<bool> is_kept(face.VertexCount(), false);
  for (int v : reduced.vertices) is_kept[v] = true;
  for (int v = 0; v < face.VertexCount(); v += 5) {
    if (is_kept[v]) continue;
    const double d = DistanceToMesh(face.neutral.col(v), kept, reduced.triangles);
    worst = std::max(worst, d);
    sum += d;
    ++count;
  }
  ASSERT_GT(count, 1000);
  RecordProperty("max_deviation_mm", std::to_string(worst));
  RecordProperty("mean_deviation_mm", std::to_string(sum / count));
  std::printf(
      "reduced to %zu triangles, %d vertices in %.0f ms; removed vertices off the surface: mean %.3f mm, "
      "max %.3f mm\n",
      reduced.triangles.size(), n, ms, sum / count, worst);
  EXPECT_LT(sum / count, 0.12);
  EXPECT_LT(worst, 0.8);
}

TEST(Simplify, AMeshAtOrBelowTheTargetComesBackWhole) {
  const LoadedFace loaded = LoadTestFace("default");
  const FaceModel& face = loaded.face;
  const DisplayMesh same = SimplifyForDisplay(face.neutral, face.triangles, face.TriangleCount());
  ASSERT_EQ(static_cast<int>(same.vertices.size()), face.VertexCount());
  for (int v = 0; v < face.VertexCount(); v += 997) EXPECT_EQ(same.vertices[v], v);
  EXPECT_EQ(same.triangles, face.triangles);
}

TEST(Simplify, RefusesBadInputWithAMessage) {
  Eigen::Matrix3Xd p(3, 5);
  p << 0, 1, 0, 0, 1,  //
      0, 0, 1, 0, 1,   //
      0, 0, 0, 1, 1;
  std::vector<Eigen::Vector3i> tris = {{0, 1, 2}, {0, 1, 3}, {0, 1, 4}, {0, 2, 3}, {1, 2, 3}};
  try {
    SimplifyForDisplay(p, tris, 2);
    ADD_FAILURE() << "a target of 2 triangles was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("below 4"), std::string::npos) << e.what();
  }
  try {
    SimplifyForDisplay(p, {{0, 1, 7}}, 4);
    ADD_FAILURE() << "a corner outside the vertices was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("outside the 5 vertices"), std::string::npos) << e.what();
  }
  try {
    SimplifyForDisplay(p, {{0, 1, 2}}, 4, {5});
    ADD_FAILURE() << "a vertex to keep outside the mesh was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("vertex 5 to keep"), std::string::npos) << e.what();
  }
  // Three triangles on the edge 0–1: OpenMesh cannot hold it.
  try {
    SimplifyForDisplay(p, tris, 4);
    ADD_FAILURE() << "a non-manifold edge was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("non-manifold"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace facecap
