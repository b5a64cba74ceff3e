// Tests of the GeoFace reader (muscle/geoface.h) and the project's GeoFace asset
// (assets/faces/geoface): counts, names, orientation, topology, the mirror map, the asset's
// additions, and the messages for malformed or missing data.
//
// The GeoFace data is reference input read from FACECAP_GEOFACE_DIR (or the build's default
// folder); a missing folder fails these tests rather than skipping them.
#include "muscle/geoface.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "capture/testing/test_tmp.h"
#include "muscle/face_io.h"
#include "test_faces.h"
#include "util/error.h"
#include "util/file_util.h"

namespace facecap {
namespace {

namespace fs = std::filesystem;

constexpr double kTol = 1e-12;
constexpr double kWeightTol = 1e-9;  // jaw weights that the rule makes exactly 0 or 1
constexpr int kVertices = 478;
constexpr int kTriangles = 876;
constexpr int kHalfNodes = 256;
constexpr int kMidLineNodes = 34;

std::vector<std::string> ReadLines(const fs::path& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

void WriteLines(const fs::path& path, const std::vector<std::string>& lines) {
  std::string text;
  for (const std::string& l : lines) text += l + "\n";
  WriteFileAtomic(path, text);
}

// A copy of the GeoFace files in a temporary folder, for corrupting one of them.
fs::path CopyGeoFace() {
  const fs::path dir = TestTempDir();
  for (const char* file : {"faceline.dat", "index.dat", "muscle.dat"}) {
    fs::copy_file(GeoFaceTestDir() / file, dir / file, fs::copy_options::overwrite_existing);
  }
  return dir;
}

// The InputError message of LoadGeoFace(dir); "" if it loads.
std::string LoadError(const fs::path& dir) {
  try {
    LoadGeoFace(dir);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

void ExpectHas(const std::string& message, const std::string& part) {
  EXPECT_NE(message.find(part), std::string::npos) << "'" << part << "' not in: " << message;
}

class GeoFaceTest : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (HaveGeoFaceData(GeoFaceTestDir())) data_ = new GeoFaceData(LoadGeoFace(GeoFaceTestDir()));
  }
  static void TearDownTestSuite() {
    delete data_;
    data_ = nullptr;
  }
  void SetUp() override {
    ASSERT_TRUE(HaveGeoFaceData(GeoFaceTestDir()));
    ASSERT_NE(data_, nullptr);
  }
  static const GeoFaceData& data() { return *data_; }

 private:
  static GeoFaceData* data_;
};
GeoFaceData* GeoFaceTest::data_ = nullptr;

TEST_F(GeoFaceTest, LoadsVerticesAndTriangles) {
  EXPECT_EQ(data().vertices.cols(), kVertices);
  EXPECT_EQ(static_cast<int>(data().triangles.size()), kTriangles);
  EXPECT_EQ(data().half_node_count, kHalfNodes);
  EXPECT_TRUE(data().vertices.allFinite());
  for (const auto& t : data().triangles) {
    for (int k = 0; k < 3; ++k) {
      ASSERT_GE(t[k], 0);
      ASSERT_LT(t[k], kVertices);
    }
    EXPECT_TRUE(t[0] != t[1] && t[1] != t[2] && t[0] != t[2]);
  }
  // No triangle twice, whatever its corner order.
  std::set<std::array<int, 3>> seen;
  for (const auto& t : data().triangles) {
    std::array<int, 3> key{t[0], t[1], t[2]};
    std::sort(key.begin(), key.end());
    EXPECT_TRUE(seen.insert(key).second) << t.transpose();
  }
}

TEST_F(GeoFaceTest, ReadsTheEighteenWatersMusclesWithNames) {
  const std::vector<std::string> expected = {
      "L_Zygomatic_Major",        "R_Zygomatic_Major",        "L_Angular_Depressor",    "R_Angular_Depressor",
      "Left_Frontalis_Inner",     "Right_Frontalis_Inner",    "Left_Frontalis_Major",   "Right_Frontalis_Major",
      "Left_Frontalis_Outer",     "Right_Frontalis_Outer",    "Left_Labi_Nasi",         "Right_Labi_Nasi",
      "Left_Inner_Labi_Nasi",     "Right_Inner_Labi_Nasi",    "Left_Lateral_Corigator", "Right_Lateral_Corigator",
      "Left_Secondary_Frontalis", "Right_Secondary_Frontalis"};
  ASSERT_EQ(data().muscles.size(), expected.size());
  for (size_t i = 0; i < expected.size(); ++i) {
    const Muscle& m = data().muscles[i];
    EXPECT_EQ(m.name, expected[i]);
    EXPECT_EQ(m.type, MuscleType::kLinear);
    EXPECT_EQ(m.profile, MuscleProfile::kWaters);
    EXPECT_NO_THROW(m.Validate());
    // Left/right twins name each other.
    EXPECT_EQ(m.mirror, expected[i ^ 1u]) << m.name;
  }
  // The first muscle as written in muscle.dat: head (insertion) line, then tail (origin) line,
  // then Rs Rf zone clamp.
  const Muscle& zyg = data().muscles[0];
  EXPECT_LE((zyg.insertion - Eigen::Vector3d(-1.57, -2.221, 7.82)).norm(), kTol);
  EXPECT_LE((zyg.origin - Eigen::Vector3d(-3.805, 0.868, 6.6)).norm(), kTol);
  EXPECT_NEAR(zyg.rs, 0.1, kTol);
  EXPECT_NEAR(zyg.rf, 4.8, kTol);
  EXPECT_NEAR(zyg.zone_rad, 45.0 * std::numbers::pi / 180.0, kTol);
  EXPECT_NEAR(zyg.max, 1.0, kTol);
  EXPECT_EQ(zyg.min, 0.0);
}

TEST_F(GeoFaceTest, TrianglesFaceTheViewer) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int toward = 0;
  for (const auto& t : data().triangles) {
    const Eigen::Vector3d a = data().vertices.col(t[0]);
    const Eigen::Vector3d n = (data().vertices.col(t[1]) - a).cross(data().vertices.col(t[2]) - a);
    sum += n;
    if (n.z() > 0.0) ++toward;
  }
  // The area-weighted mean normal points along +z, and nearly every triangle faces +z.
  EXPECT_GT(sum.normalized().z(), 0.9) << sum.transpose();
  EXPECT_GT(toward, 0.9 * kTriangles) << toward << " of " << kTriangles;
}

TEST_F(GeoFaceTest, MeshIsEdgeManifoldAndConsistentlyOriented) {
  // Every directed edge appears once; every undirected edge borders one or two triangles, and
  // two neighbours traverse their shared edge in opposite directions.
  std::map<std::pair<int, int>, int> directed;
  for (const auto& t : data().triangles) {
    for (int k = 0; k < 3; ++k) ++directed[{t[k], t[(k + 1) % 3]}];
  }
  int boundary = 0;
  for (const auto& [edge, count] : directed) {
    EXPECT_EQ(count, 1) << "edge " << edge.first << "-" << edge.second;
    if (!directed.count({edge.second, edge.first})) ++boundary;
  }
  EXPECT_GT(boundary, 0);  // an open mask, not a closed head
  // OpenMesh accepts every triangle (it refuses complex edges and vertices).
  EXPECT_NO_THROW(LoadFace("geoface:" + GeoFaceTestDir().string()));
}

TEST_F(GeoFaceTest, MirrorMapIsAnInvolutionReflectingX) {
  const auto& mirror = data().mirror_of;
  ASSERT_EQ(static_cast<int>(mirror.size()), kVertices);
  int on_mid_line = 0;
  for (int v = 0; v < kVertices; ++v) {
    ASSERT_GE(mirror[v], 0);
    ASSERT_LT(mirror[v], kVertices);
    EXPECT_EQ(mirror[mirror[v]], v);
    const Eigen::Vector3d p = data().vertices.col(v);
    const Eigen::Vector3d q = data().vertices.col(mirror[v]);
    EXPECT_EQ(q, Eigen::Vector3d(-p.x(), p.y(), p.z())) << v;
    if (mirror[v] == v) {
      ++on_mid_line;
      EXPECT_EQ(p.x(), 0.0);
    }
  }
  EXPECT_EQ(on_mid_line, kMidLineNodes);
  EXPECT_EQ(kHalfNodes * 2 - kMidLineNodes, kVertices);
  // The triangle set maps onto itself.
  std::set<std::array<int, 3>> tris;
  for (const auto& t : data().triangles) {
    std::array<int, 3> key{t[0], t[1], t[2]};
    std::sort(key.begin(), key.end());
    tris.insert(key);
  }
  for (const auto& t : data().triangles) {
    std::array<int, 3> key{mirror[t[0]], mirror[t[1]], mirror[t[2]]};
    std::sort(key.begin(), key.end());
    EXPECT_TRUE(tris.count(key)) << t.transpose();
  }
}

TEST_F(GeoFaceTest, GeoFaceDirHonoursTheEnvironment) {
  const char* old = std::getenv("FACECAP_GEOFACE_DIR");
  const std::string saved = old ? old : "";
  setenv("FACECAP_GEOFACE_DIR", "/some/where", 1);
  EXPECT_EQ(GeoFaceDir("/fallback"), fs::path("/some/where"));
  unsetenv("FACECAP_GEOFACE_DIR");
  EXPECT_EQ(GeoFaceDir("/fallback"), fs::path("/fallback"));
  if (old) setenv("FACECAP_GEOFACE_DIR", saved.c_str(), 1);
}

// ---------------------------------------------------------------------------------------------
// The project's asset: GeoFace plus three ellipsoid muscles, jaw, eyes and markers.

class GeoFaceAssetTest : public GeoFaceTest {
 protected:
  static void SetUpTestSuite() {
    GeoFaceTest::SetUpTestSuite();
    if (HaveGeoFaceData(GeoFaceTestDir())) {
      loaded_ = new LoadedFace(LoadFace("geoface:" + GeoFaceTestDir().string()));
    }
  }
  static void TearDownTestSuite() {
    delete loaded_;
    loaded_ = nullptr;
    GeoFaceTest::TearDownTestSuite();
  }
  void SetUp() override {
    GeoFaceTest::SetUp();
    ASSERT_NE(loaded_, nullptr);
  }
  static const FaceModel& face() { return loaded_->face; }
  static int Marker(const std::string& name) {
    for (const MarkerSpec& m : face().rig.markers) {
      if (m.name == name) return m.vertex;
    }
    ADD_FAILURE() << "no marker " << name;
    return 0;
  }

 private:
  static LoadedFace* loaded_;
};
LoadedFace* GeoFaceAssetTest::loaded_ = nullptr;

TEST_F(GeoFaceAssetTest, AddsThreeEllipsoidMusclesJawEyesAndMarkers) {
  EXPECT_EQ(face().VertexCount(), kVertices);
  EXPECT_EQ(face().TriangleCount(), kTriangles);
  ASSERT_EQ(face().rig.muscles.size(), 21u);
  for (size_t i = 0; i < 18; ++i) {
    EXPECT_EQ(face().rig.muscles[i].name, data().muscles[i].name);
    EXPECT_EQ(face().rig.muscles[i].profile, MuscleProfile::kWaters);
  }
  const std::vector<std::string> added = {"Left_Orbicularis_Oculi", "Right_Orbicularis_Oculi", "Orbicularis_Oris"};
  for (size_t i = 0; i < added.size(); ++i) {
    EXPECT_EQ(face().rig.muscles[18 + i].name, added[i]);
    EXPECT_EQ(face().rig.muscles[18 + i].type, MuscleType::kEllipsoid);
  }
  EXPECT_GT(face().rig.jaw.max_rad, 0.0);
  EXPECT_LE(face().rig.jaw.min_rad, 0.0);
  EXPECT_EQ(face().rig.eyes.size(), 2u);
  // 21 muscles, jaw, gaze yaw and pitch, a blink per eye (the rim of its eye hole closes).
  EXPECT_EQ(face().DofCount(), 26);
  const std::vector<std::string> markers = {
      "forehead",       "left_outer_eye", "below_nose",  "right_outer_eye",   "left_mid_brow",
      "right_mid_brow", "left_cheek",     "right_cheek", "left_mouth_corner", "right_mouth_corner",
      "upper_lip",      "lower_lip",      "chin"};
  ASSERT_EQ(face().rig.markers.size(), markers.size());
  for (size_t i = 0; i < markers.size(); ++i) {
    EXPECT_EQ(face().rig.markers[i].name, markers[i]);
    EXPECT_EQ(face().rig.markers[i].role, i < 4 ? MarkerRole::kAnchor : MarkerRole::kExpression);
  }
  // The asset's vertex order is GeoFace's.
  EXPECT_EQ(face().neutral, data().vertices);
}

TEST_F(GeoFaceAssetTest, JawWeightsFollowTheMouth) {
  const auto& w = face().jaw_weights;
  ASSERT_EQ(static_cast<int>(w.size()), kVertices);
  EXPECT_NEAR(w[Marker("lower_lip")], 1.0, kWeightTol);
  EXPECT_NEAR(w[Marker("chin")], 1.0, kWeightTol);
  EXPECT_NEAR(w[Marker("upper_lip")], 0.0, kWeightTol);
  EXPECT_NEAR(w[Marker("forehead")], 0.0, kWeightTol);
  EXPECT_NEAR(w[Marker("below_nose")], 0.0, kWeightTol);
  for (double x : w) {
    EXPECT_GE(x, 0.0);
    EXPECT_LE(x, 1.0);
  }
}

TEST_F(GeoFaceAssetTest, MarkersAndEyesAreMirrored) {
  const auto& mirror = data().mirror_of;
  for (const auto& [l, r] :
       std::vector<std::pair<std::string, std::string>>{{"left_outer_eye", "right_outer_eye"},
                                                        {"left_mid_brow", "right_mid_brow"},
                                                        {"left_cheek", "right_cheek"},
                                                        {"left_mouth_corner", "right_mouth_corner"}}) {
    EXPECT_EQ(mirror[Marker(l)], Marker(r)) << l;
    EXPECT_LT(face().neutral(0, Marker(l)), 0.0) << l << " is on the −x side";
  }
  const auto& eyes = face().rig.eyes;
  ASSERT_EQ(eyes.size(), 2u);
  EXPECT_LE((eyes[1].centre - Eigen::Vector3d(-eyes[0].centre.x(), eyes[0].centre.y(), eyes[0].centre.z())).norm(),
            kTol);
}

// ---------------------------------------------------------------------------------------------
// Malformed and missing data.

TEST(GeoFaceErrors, TruncatedFacelineNamesFileAndLine) {
  ASSERT_TRUE(HaveGeoFaceData(GeoFaceTestDir()));
  const fs::path dir = CopyGeoFace();
  std::vector<std::string> lines = ReadLines(dir / "faceline.dat");
  lines.resize(100);  // header + 99 of 256 nodes
  WriteLines(dir / "faceline.dat", lines);
  const std::string message = LoadError(dir);
  ExpectHas(message, (dir / "faceline.dat").string() + ":100:");
  ExpectHas(message, "ends early");
}

TEST(GeoFaceErrors, PolygonIndexOutOfRangeNamesFileAndLine) {
  ASSERT_TRUE(HaveGeoFaceData(GeoFaceTestDir()));
  const fs::path dir = CopyGeoFace();
  std::vector<std::string> lines = ReadLines(dir / "index.dat");
  lines[4] = "1   2   999  4";  // line 5
  WriteLines(dir / "index.dat", lines);
  const std::string message = LoadError(dir);
  ExpectHas(message, (dir / "index.dat").string() + ":5:");
  ExpectHas(message, "999");
  // Index 0 (the files are 1-based) too.
  lines[4] = "0   2   5  4";
  WriteLines(dir / "index.dat", lines);
  ExpectHas(LoadError(dir), (dir / "index.dat").string() + ":5:");
}

TEST(GeoFaceErrors, NonNumberNamesFileLineAndToken) {
  ASSERT_TRUE(HaveGeoFaceData(GeoFaceTestDir()));
  const fs::path dir = CopyGeoFace();
  std::vector<std::string> lines = ReadLines(dir / "faceline.dat");
  lines[2] = "0.000  abc  8.980";  // line 3
  WriteLines(dir / "faceline.dat", lines);
  std::string message = LoadError(dir);
  ExpectHas(message, (dir / "faceline.dat").string() + ":3:");
  ExpectHas(message, "'abc'");

  // The same in muscle.dat (line 6 holds the first muscle's Rs Rf zone clamp).
  fs::copy_file(GeoFaceTestDir() / "faceline.dat", dir / "faceline.dat", fs::copy_options::overwrite_existing);
  lines = ReadLines(dir / "muscle.dat");
  ASSERT_EQ(lines[2], "L_Zygomatic_Major");
  lines[5] = " 0.1      4.8x    45.0    1.0";
  WriteLines(dir / "muscle.dat", lines);
  message = LoadError(dir);
  ExpectHas(message, (dir / "muscle.dat").string() + ":6:");
  ExpectHas(message, "'4.8x'");
}

TEST(GeoFaceErrors, NodeOnTheWrongSideNamesFileAndLine) {
  ASSERT_TRUE(HaveGeoFaceData(GeoFaceTestDir()));
  const fs::path dir = CopyGeoFace();
  std::vector<std::string> lines = ReadLines(dir / "faceline.dat");
  lines[4] = "0.509    -2.230     8.865";  // line 5, x > 0
  WriteLines(dir / "faceline.dat", lines);
  const std::string message = LoadError(dir);
  ExpectHas(message, (dir / "faceline.dat").string() + ":5:");
  ExpectHas(message, "x > 0");
}

TEST(GeoFaceErrors, InvalidMuscleNamesFileAndLine) {
  ASSERT_TRUE(HaveGeoFaceData(GeoFaceTestDir()));
  const fs::path dir = CopyGeoFace();
  std::vector<std::string> lines = ReadLines(dir / "muscle.dat");
  lines[5] = " 4.9      4.8    45.0    1.0";  // Rs > Rf
  WriteLines(dir / "muscle.dat", lines);
  const std::string message = LoadError(dir);
  ExpectHas(message, (dir / "muscle.dat").string() + ":");
  ExpectHas(message, "muscle 'L_Zygomatic_Major'");
}

TEST(GeoFaceErrors, TruncatedMuscleDatNamesFileAndLine) {
  ASSERT_TRUE(HaveGeoFaceData(GeoFaceTestDir()));
  const fs::path dir = CopyGeoFace();
  std::vector<std::string> lines = ReadLines(dir / "muscle.dat");
  lines.resize(10);
  WriteLines(dir / "muscle.dat", lines);
  const std::string message = LoadError(dir);
  ExpectHas(message, (dir / "muscle.dat").string() + ":");
  ExpectHas(message, "ends early");
}

TEST(GeoFaceErrors, MissingMuscleDatNamesFileAndVariable) {
  ASSERT_TRUE(HaveGeoFaceData(GeoFaceTestDir()));
  const fs::path dir = CopyGeoFace();
  fs::remove(dir / "muscle.dat");
  const std::string message = LoadError(dir);
  ExpectHas(message, (dir / "muscle.dat").string());
  ExpectHas(message, "FACECAP_GEOFACE_DIR");
}

TEST(GeoFaceErrors, MissingFolderNamesVariable) {
  const fs::path dir = TestTempDir() / "no_such_folder";
  const std::string message = LoadError(dir);
  ExpectHas(message, "FACECAP_GEOFACE_DIR");
  ExpectHas(message, "faceline.dat");
  // The same through the face asset.
  try {
    LoadFace("geoface:" + dir.string());
    ADD_FAILURE() << "loaded a face from a missing folder";
  } catch (const InputError& e) {
    ExpectHas(e.what(), "FACECAP_GEOFACE_DIR");
  }
}

}  // namespace
}  // namespace facecap
