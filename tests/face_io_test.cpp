// Tests of face loading and saving (muscle/face_io.h, docs/formats.md): the muscles file and the
// face asset round trip, every malformed face/muscles/presets file gives an InputError naming the
// file and the field, bare meshes load as faces without muscles.
#include "muscle/face_io.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "capture/testing/test_tmp.h"
#include "muscle/geoface.h"
#include "muscle/presets.h"
#include "test_faces.h"
#include "util/error.h"
#include "util/file_util.h"

namespace facecap {
namespace {

namespace fs = std::filesystem;

constexpr double kTol = 1e-12;         // values through degrees/radians and normalisation
constexpr double kPositionTol = 1e-6;  // positions through OBJ text
constexpr double kPi = std::numbers::pi;

// A fresh folder for this test under FACECAP_TEST_TMPDIR (or the system's temporary folder).
fs::path TestTempDir(const std::string& suffix = "") {
  fs::path base = fs::temp_directory_path();
  if (const char* env = std::getenv("FACECAP_TEST_TMPDIR"); env && *env) base = env;
  const auto* info = testing::UnitTest::GetInstance()->current_test_info();
  const fs::path dir = base / (std::string("face_io_test_") + info->test_suite_name() + "_" + info->name() + suffix);
  fs::remove_all(dir);
  fs::create_directories(dir);
  facecap::test_tmp::Register(dir);
  return dir;
}

void ExpectHas(const std::string& message, const std::string& part) {
  EXPECT_NE(message.find(part), std::string::npos) << "'" << part << "' not in: " << message;
}

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const size_t pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << "'" << from << "' not in the template";
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

// ---------------------------------------------------------------------------------------------
// Comparisons.

void ExpectSameMuscle(const Muscle& a, const Muscle& b) {
  SCOPED_TRACE(a.name);
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.type, b.type);
  EXPECT_EQ(a.mirror, b.mirror);
  EXPECT_EQ(a.min, b.min);
  EXPECT_EQ(a.max, b.max);
  if (a.type == MuscleType::kLinear) {
    EXPECT_EQ(a.profile, b.profile);
    EXPECT_EQ(a.origin, b.origin);
    EXPECT_EQ(a.insertion, b.insertion);
    EXPECT_NEAR(a.zone_rad, b.zone_rad, kTol);  // stored in degrees
    EXPECT_EQ(a.rs, b.rs);
    EXPECT_EQ(a.rf, b.rf);
  } else {
    EXPECT_EQ(a.centre, b.centre);
    EXPECT_EQ(a.semi_axes, b.semi_axes);
    EXPECT_EQ(a.axes, b.axes);
    EXPECT_EQ(a.falloff_start, b.falloff_start);
  }
}

void ExpectSameRig(const MuscleRig& a, const MuscleRig& b) {
  ASSERT_EQ(a.muscles.size(), b.muscles.size());
  for (size_t i = 0; i < a.muscles.size(); ++i) ExpectSameMuscle(a.muscles[i], b.muscles[i]);
  EXPECT_EQ(a.jaw.pivot, b.jaw.pivot);
  EXPECT_LE((a.jaw.axis - b.jaw.axis).norm(), kTol);
  EXPECT_NEAR(a.jaw.min_rad, b.jaw.min_rad, kTol);
  EXPECT_NEAR(a.jaw.max_rad, b.jaw.max_rad, kTol);
  EXPECT_NEAR(a.gaze.yaw_min_rad, b.gaze.yaw_min_rad, kTol);
  EXPECT_NEAR(a.gaze.yaw_max_rad, b.gaze.yaw_max_rad, kTol);
  EXPECT_NEAR(a.gaze.pitch_min_rad, b.gaze.pitch_min_rad, kTol);
  EXPECT_NEAR(a.gaze.pitch_max_rad, b.gaze.pitch_max_rad, kTol);
  ASSERT_EQ(a.eyes.size(), b.eyes.size());
  for (size_t i = 0; i < a.eyes.size(); ++i) {
    EXPECT_EQ(a.eyes[i].name, b.eyes[i].name);
    EXPECT_EQ(a.eyes[i].centre, b.eyes[i].centre);
    EXPECT_EQ(a.eyes[i].radius, b.eyes[i].radius);
    EXPECT_EQ(a.eyes[i].iris_radius, b.eyes[i].iris_radius);
    EXPECT_EQ(a.eyes[i].pupil_radius, b.eyes[i].pupil_radius);
    EXPECT_EQ(a.eyes[i].iris_colour, b.eyes[i].iris_colour);
  }
  ASSERT_EQ(a.markers.size(), b.markers.size());
  for (size_t i = 0; i < a.markers.size(); ++i) {
    EXPECT_EQ(a.markers[i].name, b.markers[i].name);
    EXPECT_EQ(a.markers[i].vertex, b.markers[i].vertex);
    EXPECT_EQ(a.markers[i].role, b.markers[i].role);
  }
}

// A rig exercising every field: both linear profiles, a rotated ellipsoid, twins, odd angles.
MuscleRig HandRig() {
  MuscleRig rig;
  Muscle a;
  a.name = "zygomatic_L";
  a.profile = MuscleProfile::kPaper;
  a.origin = Eigen::Vector3d(-60.1, 10.25, 20.0);
  a.insertion = Eigen::Vector3d(-25.5, -30.0, 55.125);
  a.zone_rad = 0.7123456789;
  a.rs = 12.3;
  a.rf = 45.6;
  a.min = -1.0;
  a.max = 8.5;
  a.mirror = "zygomatic_R";
  rig.muscles.push_back(a);
  Muscle b = MirroredMuscle(a);
  b.profile = MuscleProfile::kWaters;
  rig.muscles.push_back(b);
  Muscle c;
  c.name = "orbicularis_oris";
  c.type = MuscleType::kEllipsoid;
  c.centre = Eigen::Vector3d(0.0, -40.0, 60.0);
  c.semi_axes = Eigen::Vector3d(25.0, 12.5, 14.0);
  c.axes = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  c.falloff_start = 0.37;
  c.max = 4.0;
  rig.muscles.push_back(c);
  rig.jaw.pivot = Eigen::Vector3d(0.0, -10.0, -20.0);
  rig.jaw.axis = Eigen::Vector3d(1.0, 0.0, 0.0);
  rig.jaw.min_rad = -0.05;
  rig.jaw.max_rad = 0.45;
  rig.gaze = {-0.6, 0.61, -0.41, 0.4};
  EyeSpec left;
  left.name = "left";
  left.centre = Eigen::Vector3d(-32.0, 30.0, 45.0);
  left.radius = 12.0;
  left.iris_radius = 5.9;
  left.pupil_radius = 2.3;
  left.iris_colour = Eigen::Vector3f(0.31f, 0.44f, 0.62f);
  EyeSpec right = left;
  right.name = "right";
  right.centre.x() = 32.0;
  rig.eyes = {left, right};
  rig.markers = {{"forehead", 3, MarkerRole::kAnchor}, {"chin", 1, MarkerRole::kExpression}};
  return rig;
}

TEST(MuscleRigIo, FormatParseRoundTrip) {
  const MuscleRig rig = HandRig();
  ASSERT_NO_THROW(rig.Validate(4));
  const std::string text = FormatMuscleRig(rig);
  const MuscleRig back = ParseMuscleRig(text, "rig.json", 4);
  ExpectSameRig(rig, back);
  // A second trip reproduces the text exactly.
  EXPECT_EQ(FormatMuscleRig(back), text);
}

TEST(MuscleRigIo, SaveLoadRoundTripOfTheGeoFaceRig) {
  ASSERT_TRUE(HaveGeoFaceData());
  const LoadedFace geo = LoadFace("geoface:" + GeoFaceTestDir().string());
  const fs::path path = TestTempDir() / "muscles.json";
  SaveMuscleRig(geo.face.rig, path);
  ExpectSameRig(geo.face.rig, LoadMuscleRig(path, geo.face.VertexCount()));
}

TEST(MuscleRigIo, OptionalFieldsTakeTheirDefaults) {
  const std::string text = R"({"format": "facecap.muscles", "version": 1, "muscles": [
    {"name": "m", "type": "linear", "origin": [0,0,0], "insertion": [0,0,1], "zone_deg": 30,
     "rs": 1, "rf": 2},
    {"name": "e", "type": "ellipsoid", "centre": [0,0,0], "semi_axes": [1,2,3]}]})";
  const MuscleRig rig = ParseMuscleRig(text, "defaults.json", 1);
  ASSERT_EQ(rig.muscles.size(), 2u);
  EXPECT_EQ(rig.muscles[0].profile, MuscleProfile::kPaper);
  EXPECT_EQ(rig.muscles[0].min, 0.0);
  EXPECT_EQ(rig.muscles[0].max, 1.0);
  EXPECT_TRUE(rig.muscles[0].mirror.empty());
  EXPECT_EQ(rig.muscles[1].axes, Eigen::Matrix3d::Identity());
  EXPECT_EQ(rig.muscles[1].falloff_start, 0.5);
}

TEST(MuscleRigIo, DuplicateNameInOneFileIsAnError) {
  const std::string text = R"({"format": "facecap.muscles", "version": 1, "muscles": [
    {"name": "m", "type": "linear", "origin": [0,0,0], "insertion": [0,0,1], "zone_deg": 30,
     "rs": 1, "rf": 2},
    {"name": "m", "type": "linear", "origin": [0,0,0], "insertion": [0,0,1], "zone_deg": 30,
     "rs": 1, "rf": 3}]})";
  try {
    ParseMuscleRig(text, "twice.json", 1);
    ADD_FAILURE() << "accepted a muscle name twice";
  } catch (const InputError& e) {
    ExpectHas(e.what(), "twice.json.muscles[1]");
    ExpectHas(e.what(), "duplicate muscle name 'm'");
  }
}

TEST(MuscleRigIo, MusclesFileReplacesGeoFaceMuscleOfTheSameName) {
  // formats.md: with geoface_muscles the muscles file adds to muscle.dat's muscles, and an
  // entry with the same name replaces one.
  ASSERT_TRUE(HaveGeoFaceData());
  const fs::path dir = TestTempDir();
  const fs::path asset = AssetsDir() / "faces/geoface";
  std::string face = ReadTextFile(asset / "face.json");
  face = Replace(face, R"("muscles": "muscles.json")", R"("muscles": ")" + (dir / "muscles.json").string() + '"');
  face = Replace(face, R"("presets": "presets.json")", R"("presets": ")" + (asset / "presets.json").string() + '"');
  face =
      Replace(face, R"({"geoface_dir": ")", R"({"geoface_dir": ")" + GeoFaceTestDir().string() + R"(", "unused": ")");
  WriteFileAtomic(dir / "face.json", face);
  std::string muscles = ReadTextFile(asset / "muscles.json");
  muscles = Replace(muscles, R"("muscles": [)", R"("muscles": [
    {"name": "L_Zygomatic_Major", "type": "linear", "profile": "waters",
     "origin": [-3.805, 0.868, 6.6], "insertion": [-1.57, -2.221, 7.82], "zone_deg": 45.0,
     "rs": 0.1, "rf": 5.5, "min": 0.0, "max": 1.0, "mirror": "R_Zygomatic_Major"},)");
  WriteFileAtomic(dir / "muscles.json", muscles);
  const LoadedFace loaded = LoadFace((dir / "face.json").string());
  ASSERT_EQ(loaded.face.rig.muscles.size(), 21u);
  EXPECT_EQ(loaded.face.rig.muscles[0].name, "L_Zygomatic_Major");
  EXPECT_EQ(loaded.face.rig.muscles[0].rf, 5.5);
}

// ---------------------------------------------------------------------------------------------
// Face assets.

void ExpectSameFace(const LoadedFace& a, const LoadedFace& b) {
  const FaceModel& fa = a.face;
  const FaceModel& fb = b.face;
  EXPECT_EQ(fa.name, fb.name);
  EXPECT_EQ(fa.units, fb.units);
  EXPECT_EQ(fa.mm_per_unit, fb.mm_per_unit);
  EXPECT_EQ(fa.skin_colour, fb.skin_colour);
  ASSERT_EQ(fa.VertexCount(), fb.VertexCount());
  EXPECT_LE((fa.neutral - fb.neutral).cwiseAbs().maxCoeff(), kPositionTol);
  EXPECT_EQ(fa.triangles, fb.triangles);
  EXPECT_EQ(fa.jaw_weights, fb.jaw_weights);
  EXPECT_EQ(fa.landmarks, fb.landmarks);
  ExpectSameRig(fa.rig, fb.rig);
  EXPECT_EQ(a.presets.names, b.presets.names);
  ASSERT_EQ(a.presets.dofs.size(), b.presets.dofs.size());
  for (size_t i = 0; i < a.presets.dofs.size(); ++i) {
    EXPECT_EQ(a.presets.dofs[i], b.presets.dofs[i]) << a.presets.names[i];
  }
}

TEST(FaceAssetIo, SaveLoadRoundTripOfGeoFace) {
  ASSERT_TRUE(HaveGeoFaceData());
  const LoadedFace geo = LoadFace("geoface:" + GeoFaceTestDir().string());
  ASSERT_EQ(geo.presets.names.size(), 7u);
  const fs::path dir = TestTempDir();
  SaveFaceAsset(geo.face, geo.presets, dir);
  for (const char* file : {"face.json", "head.obj", "muscles.json", "presets.json"}) {
    EXPECT_TRUE(fs::exists(dir / file)) << file;
  }
  const LoadedFace back = LoadFace(dir.string());
  ExpectSameFace(geo, back);
  EXPECT_EQ(back.face.source_dir, dir);
  // The face.json path itself loads the same face.
  ExpectSameFace(back, LoadFace((dir / "face.json").string()));
}

TEST(FaceAssetIo, SaveLoadRoundTripOfAnEditedFace) {
  ASSERT_TRUE(HaveGeoFaceData());
  LoadedFace geo = LoadFace("geoface:" + GeoFaceTestDir().string());
  // Edits the GUI makes: tune a muscle, move the jaw, rename, add a landmark and a preset.
  geo.face.name = "edited";
  geo.face.rig.muscles[0].rf *= 1.1;
  geo.face.rig.jaw.max_rad = 0.3;
  geo.face.landmarks["menton"] = 40;
  geo.face.jaw_weights[5] = 0.25;
  Eigen::VectorXd smile = geo.face.NeutralDofs();
  smile[0] = 0.5;
  geo.presets.Set("half_smile", smile);
  const fs::path dir = TestTempDir();
  SaveFaceAsset(geo.face, geo.presets, dir);
  const LoadedFace back = LoadFace(dir.string());
  ExpectSameFace(geo, back);
  EXPECT_EQ(back.presets.names.back(), "half_smile");
}

TEST(FaceAssetIo, BareMeshIsAFaceWithoutMuscles) {
  const fs::path dir = TestTempDir();
  WriteFileAtomic(dir / "quad.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n");
  const LoadedFace loaded = LoadFace((dir / "quad.obj").string());
  EXPECT_EQ(loaded.face.name, "quad");
  EXPECT_EQ(loaded.face.VertexCount(), 4);
  EXPECT_EQ(loaded.face.TriangleCount(), 2);  // the quad is triangulated
  EXPECT_TRUE(loaded.face.rig.muscles.empty());
  EXPECT_TRUE(loaded.face.rig.eyes.empty());
  EXPECT_EQ(loaded.face.DofCount(), 1);  // the jaw alone
  EXPECT_EQ(loaded.face.jaw_weights, std::vector<double>(4, 0.0));
  EXPECT_EQ(loaded.presets.names, std::vector<std::string>{"neutral"});
}

TEST(FaceAssetIo, LoadFaceNamesWhatIsMissing) {
  auto error = [](const std::string& spec) -> std::string {
    try {
      LoadFace(spec);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  std::string message = error("nonexistent");
  ExpectHas(message, "nonexistent");
  ExpectHas(message, "no such face");
  ExpectHas(error(""), "no face given");
  ExpectHas(error("geoface:"), "geoface:");
  const fs::path dir = TestTempDir();
  message = error(dir.string());  // a folder without face.json
  ExpectHas(message, (dir / "face.json").string());
  WriteFileAtomic(dir / "broken.obj", "this is not a mesh\n");
  ExpectHas(error((dir / "broken.obj").string()), "broken.obj");
}

// ---------------------------------------------------------------------------------------------
// Malformed files. A small valid asset (a square of two triangles) and, per case, one defect.

constexpr const char* kMesh = "v 0 0 0\nv 10 0 0\nv 10 10 0\nv 0 10 0\nf 1 2 3\nf 1 3 4\n";

constexpr const char* kFace = R"({
  "format": "facecap.face", "version": 1,
  "name": "tiny", "units": "mm", "mm_per_unit": 1.0,
  "mesh": "mesh.obj",
  "jaw_weights": [0.0, 0.0, 1.0, 1.0],
  "landmarks": {"nasion": 0},
  "muscles": "muscles.json",
  "presets": "presets.json"
})";

constexpr const char* kMuscles = R"({
  "format": "facecap.muscles", "version": 1,
  "muscles": [
    {"name": "m1", "type": "linear", "profile": "paper", "origin": [5, 5, -10],
     "insertion": [5, 5, 0], "zone_deg": 30, "rs": 5, "rf": 20, "min": 0, "max": 2},
    {"name": "e1", "type": "ellipsoid", "centre": [5, 5, 0], "semi_axes": [5, 5, 5],
     "falloff_start": 0.5, "min": 0, "max": 1}
  ],
  "jaw": {"pivot": [5, 20, -5], "axis": [1, 0, 0], "min_deg": -2, "max_deg": 20},
  "markers": [{"name": "mk", "vertex": 1, "role": "expression"}]
})";

constexpr const char* kPresets = R"({
  "format": "facecap.presets", "version": 1,
  "presets": {"neutral": {}, "happiness": {"m1": 1.0, "jaw": 0.1}}
})";

fs::path WriteTinyAsset(const fs::path& dir, const std::string& face, const std::string& muscles,
                        const std::string& presets) {
  fs::create_directories(dir);
  WriteFileAtomic(dir / "mesh.obj", kMesh);
  WriteFileAtomic(dir / "face.json", face);
  WriteFileAtomic(dir / "muscles.json", muscles);
  WriteFileAtomic(dir / "presets.json", presets);
  return dir;
}

TEST(FaceAssetIo, TinyAssetLoads) {
  const fs::path dir = WriteTinyAsset(TestTempDir(), kFace, kMuscles, kPresets);
  const LoadedFace loaded = LoadFace(dir.string());
  EXPECT_EQ(loaded.face.name, "tiny");
  EXPECT_EQ(loaded.face.VertexCount(), 4);
  EXPECT_EQ(loaded.face.rig.muscles.size(), 2u);
  EXPECT_EQ(loaded.face.jaw_weights, (std::vector<double>{0.0, 0.0, 1.0, 1.0}));
  EXPECT_EQ(loaded.face.landmarks.at("nasion"), 0);
  EXPECT_NEAR(loaded.face.rig.jaw.max_rad, 20.0 * kPi / 180.0, kTol);
  EXPECT_FALSE(loaded.face.HasGaze());
  const int happy = loaded.presets.Index("happiness");
  ASSERT_GE(happy, 0);
  EXPECT_EQ(loaded.presets.Index("neutral"), 0);  // standard order
  EXPECT_EQ(loaded.presets.dofs[happy][loaded.face.DofIndex("m1")], 1.0);
  EXPECT_EQ(loaded.presets.dofs[happy][loaded.face.DofIndex("jaw")], 0.1);
  EXPECT_EQ(loaded.presets.dofs[happy][loaded.face.DofIndex("e1")], 0.0);
}

struct MalformedCase {
  const char* name;
  const char* file;                   // which of the three files carries the defect (and is named)
  const char* from;                   // text in the valid template …
  const char* to;                     // … replaced by this
  std::vector<std::string> expected;  // parts of the message besides the file's name
};

class MalformedAssetTest : public testing::TestWithParam<MalformedCase> {};

TEST_P(MalformedAssetTest, InputErrorNamesFileAndField) {
  const MalformedCase& c = GetParam();
  const std::string file = c.file;
  const std::string face = file == "face.json" ? Replace(kFace, c.from, c.to) : kFace;
  const std::string muscles = file == "muscles.json" ? Replace(kMuscles, c.from, c.to) : kMuscles;
  const std::string presets = file == "presets.json" ? Replace(kPresets, c.from, c.to) : kPresets;
  const fs::path dir = WriteTinyAsset(TestTempDir(), face, muscles, presets);
  try {
    LoadFace(dir.string());
    ADD_FAILURE() << "loaded a face with a defect: " << c.name;
  } catch (const InputError& e) {
    const std::string message = e.what();
    ExpectHas(message, (dir / c.file).string());
    for (const std::string& part : c.expected) ExpectHas(message, part);
  }
}

const MalformedCase kMalformedCases[] = {
    // face.json
    {"FaceInvalidJson", "face.json", R"("version": 1,)", R"("version": 1, oops)", {"invalid JSON", "line 2"}},
    {"FaceWrongFormat", "face.json", "facecap.face", "facecap.muscles", {"\"format\""}},
    {"FaceNewerVersion", "face.json", R"("version": 1)", R"("version": 2)", {"version 2"}},
    {"FaceVersionNotInteger", "face.json", R"("version": 1)", R"("version": "one")", {"version"}},
    {"FaceMissingMesh", "face.json", R"("mesh": "mesh.obj",)", "", {"missing field \"mesh\""}},
    {"FaceMeshWrongType", "face.json", R"("mesh": "mesh.obj")", R"("mesh": 42)", {".mesh"}},
    {"FaceUnitsWrongType",
     "face.json",
     R"("mm_per_unit": 1.0)",
     R"("mm_per_unit": "one")",
     {".mm_per_unit", "expected a number"}},
    {"FaceNameWrongType", "face.json", R"("name": "tiny")", R"("name": 7)", {".name"}},
    {"FaceJawWeightsCount",
     "face.json",
     "[0.0, 0.0, 1.0, 1.0]",
     "[0.0, 0.0, 1.0]",
     {".jaw_weights", "3 weights", "4 vertices"}},
    {"FaceJawWeightNotANumber", "face.json", "[0.0, 0.0, 1.0, 1.0]", R"([0.0, "x", 1.0, 1.0])", {"jaw_weights[1]"}},
    {"FaceJawWeightOutOfRange",
     "face.json",
     "[0.0, 0.0, 1.0, 1.0]",
     "[0.0, 0.0, 1.5, 1.0]",
     {"jaw weight of vertex 2"}},
    {"FaceJawRuleUnknown", "face.json", "[0.0, 0.0, 1.0, 1.0]", R"({"rule": "above"})", {"jaw_weights.rule"}},
    {"FaceLandmarkNotInteger", "face.json", R"("nasion": 0)", R"("nasion": "zero")", {"landmarks.nasion"}},
    {"FaceLandmarkOutsideMesh", "face.json", R"("nasion": 0)", R"("nasion": 9)", {"landmark 'nasion'", "9"}},
    // muscles.json
    {"MusclesInvalidJson", "muscles.json", R"("muscles": [)", R"("muscles": [,)", {"invalid JSON", "line 3"}},
    {"MusclesWrongFormat", "muscles.json", "facecap.muscles", "facecap.face", {"\"format\""}},
    {"MusclesNewerVersion", "muscles.json", R"("version": 1)", R"("version": 3)", {"version 3"}},
    {"MusclesNotAnArray",
     "muscles.json",
     R"("muscles": [)",
     R"("muscles": {"a": 1}, "x": [)",
     {"\"muscles\" must be an array"}},
    {"MuscleMissingField", "muscles.json", R"("rs": 5, )", "", {"muscles[0]", "\"rs\""}},
    {"MuscleMissingName", "muscles.json", R"({"name": "e1", )", "{", {"muscles[1]", "\"name\""}},
    {"MuscleWrongType", "muscles.json", R"("rs": 5)", R"("rs": "five")", {"muscles[0].rs", "expected a number"}},
    {"MuscleVectorWrongShape",
     "muscles.json",
     R"("origin": [5, 5, -10])",
     R"("origin": [5, 5])",
     {"muscles[0].origin"}},
    {"MuscleUnknownType", "muscles.json", R"("type": "linear")", R"("type": "spiral")", {"muscles[0].type", "spiral"}},
    {"MuscleUnknownProfile",
     "muscles.json",
     R"("profile": "paper")",
     R"("profile": "bogus")",
     {"muscles[0].profile", "bogus"}},
    {"MuscleBadParameter",
     "muscles.json",
     R"("rs": 5, "rf": 20)",
     R"("rs": 25, "rf": 20)",
     {"muscles[0]", "muscle 'm1'", "rs"}},
    {"MuscleBadAxes",
     "muscles.json",
     R"("semi_axes": [5, 5, 5],)",
     R"("semi_axes": [5, 5, 5], "axes": [[1, 0, 0], [0, 1, 0]],)",
     {"muscles[1].axes"}},
    {"MuscleMirrorUnknown",
     "muscles.json",
     R"("max": 2})",
     R"("max": 2, "mirror": "m9"})",
     {"muscle 'm1'", "mirror 'm9'"}},
    {"MusclesDuplicateName", "muscles.json", R"("name": "e1")", R"("name": "m1")", {"duplicate muscle name 'm1'"}},
    {"MusclesReservedName", "muscles.json", R"("name": "e1")", R"("name": "jaw")", {"'jaw'", "reserved"}},
    {"MarkerVertexOutsideMesh", "muscles.json", R"("vertex": 1)", R"("vertex": 99)", {"marker 'mk'", "99"}},
    {"MarkerVertexWrongType", "muscles.json", R"("vertex": 1)", R"("vertex": 1.5)", {"markers[0].vertex"}},
    {"MarkerDuplicateName",
     "muscles.json",
     R"("role": "expression"})",
     R"("role": "expression"}, {"name": "mk", "vertex": 2})",
     {"duplicate marker name 'mk'"}},
    {"MarkerUnknownRole", "muscles.json", R"("role": "expression")", R"("role": "boss")", {"markers[0].role", "boss"}},
    {"JawMissingAxis", "muscles.json", R"("axis": [1, 0, 0], )", "", {".jaw", "\"axis\""}},
    {"JawZeroAxis", "muscles.json", R"("axis": [1, 0, 0])", R"("axis": [0, 0, 0])", {".jaw.axis"}},
    {"JawRangeWithoutZero", "muscles.json", R"("min_deg": -2)", R"("min_deg": 5)", {"jaw"}},
    {"EyeMissingRadius",
     "muscles.json",
     R"("markers": [)",
     R"("eyes": [{"name": "l", "centre": [0, 0, 0]}], "markers": [)",
     {"eyes[0]", "\"radius\""}},
    // presets.json
    {"PresetsInvalidJson", "presets.json", R"("version": 1,)", R"("version": 1,,)", {"invalid JSON", "line 2"}},
    {"PresetsWrongFormat", "presets.json", "facecap.presets", "facecap.face", {"\"format\""}},
    {"PresetsNewerVersion", "presets.json", R"("version": 1)", R"("version": 2)", {"version 2"}},
    {"PresetsMissingList", "presets.json", R"("presets")", R"("presetz")", {"missing field \"presets\""}},
    {"PresetUnknownDof", "presets.json", R"("m1": 1.0)", R"("nope": 1.0)", {"presets.happiness", "unknown DOF 'nope'"}},
    {"PresetOutOfBounds", "presets.json", R"("m1": 1.0)", R"("m1": 5.0)", {"presets.happiness.m1", "outside"}},
    {"PresetJawOutOfBounds", "presets.json", R"("jaw": 0.1)", R"("jaw": 1.0)", {"presets.happiness.jaw", "outside"}},
    {"PresetValueWrongType",
     "presets.json",
     R"("m1": 1.0)",
     R"("m1": "lots")",
     {"presets.happiness.m1", "expected a finite number"}},
    {"PresetNotAnObject", "presets.json", R"({"m1": 1.0, "jaw": 0.1})", "[1, 2]", {"presets.happiness"}},
};

INSTANTIATE_TEST_SUITE_P(EveryDefect, MalformedAssetTest, testing::ValuesIn(kMalformedCases),
                         [](const testing::TestParamInfo<MalformedCase>& info) {
                           return std::string(info.param.name);
                         });

TEST(FaceAssetIo, MissingReferencedFilesAreNamed) {
  const fs::path dir = TestTempDir();
  for (const auto& [from, to] :
       std::vector<std::pair<std::string, std::string>>{{R"("mesh.obj")", R"("none.obj")"},
                                                        {R"("muscles.json")", R"("gone.json")"},
                                                        {R"("presets.json")", R"("lost.json")"}}) {
    WriteTinyAsset(dir, Replace(kFace, from, to), kMuscles, kPresets);
    const std::string missing = (dir / to.substr(1, to.size() - 2)).string();
    try {
      LoadFace(dir.string());
      ADD_FAILURE() << "loaded with " << missing << " missing";
    } catch (const InputError& e) {
      ExpectHas(e.what(), missing);
    }
  }
}

TEST(MuscleRigIo, ParseMessagesNameTheSource) {
  auto error = [](const std::string& text) -> std::string {
    try {
      ParseMuscleRig(text, "tuned.json", 4);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  std::string message = error("{\n  \"format\": \"facecap.muscles\",\n  \"version\": 1,\n  ]");
  ExpectHas(message, "tuned.json");
  ExpectHas(message, "invalid JSON");
  ExpectHas(message, "line 4");
  ExpectHas(error("[1, 2]"), "tuned.json: expected a JSON object");
  ExpectHas(error(R"({"format": "facecap.muscles"})"), "\"version\"");
  EXPECT_EQ(error(R"({"format": "facecap.muscles", "version": 1})"), "");  // an empty rig
}

TEST(PresetsIo, LoadPresetsMessagesAndRoundTrip) {
  const fs::path dir = WriteTinyAsset(TestTempDir(), kFace, kMuscles, kPresets);
  const LoadedFace loaded = LoadFace(dir.string());
  // Round trip through SavePresets.
  SavePresets(loaded.presets, loaded.face, dir / "saved.json");
  const ExpressionPresets back = LoadPresets(dir / "saved.json", loaded.face);
  EXPECT_EQ(back.names, loaded.presets.names);
  for (size_t i = 0; i < back.dofs.size(); ++i) EXPECT_EQ(back.dofs[i], loaded.presets.dofs[i]);
  // A missing file.
  try {
    LoadPresets(dir / "missing.json", loaded.face);
    ADD_FAILURE() << "loaded a missing file";
  } catch (const InputError& e) {
    ExpectHas(e.what(), (dir / "missing.json").string());
  }
  // Neutral is added when a file lacks it; standard names come first.
  WriteFileAtomic(dir / "few.json",
                  R"({"format": "facecap.presets", "version": 1,
                      "presets": {"wink": {"e1": 0.5}, "anger": {"m1": 2.0}}})");
  const ExpressionPresets few = LoadPresets(dir / "few.json", loaded.face);
  EXPECT_EQ(few.names, (std::vector<std::string>{"neutral", "anger", "wink"}));
}

}  // namespace
}  // namespace facecap
