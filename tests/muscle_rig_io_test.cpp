// Tests of the muscles file (muscle/face_io.h, docs/formats.md): round trips, defaults, duplicate names, GeoFace
// muscles replaced by name, eyelids, parse messages.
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
#include "test_face_io.h"
#include "test_faces.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/json_util.h"

namespace facecap {
namespace {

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
  left.lid = {2, 1, 0, 3};  // the right eye has none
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

TEST(MuscleRigIo, LidsRoundTripAndAnEyeWithoutOneWritesNone) {
  MuscleRig rig = HandRig();
  rig.eyes[0].lid.upper_follow = 0.75;
  rig.eyes[0].lid.lower_follow = 0.25;
  rig.eyes[0].lid.shut_past_deg = 12.5;
  const std::string text = FormatMuscleRig(rig);
  Json doc = Json::parse(text);
  ASSERT_EQ(doc["eyes"].size(), 2u);
  EXPECT_EQ(doc["eyes"][0]["lid"], Json({{"upper", 2},
                                         {"lower", 1},
                                         {"inner", 0},
                                         {"outer", 3},
                                         {"upper_follow", 0.75},
                                         {"lower_follow", 0.25},
                                         {"shut_past_deg", 12.5}}));
  EXPECT_FALSE(doc["eyes"][1].contains("lid"));
  const MuscleRig back = ParseMuscleRig(text, "rig.json", 4);
  EXPECT_TRUE(back.eyes[0].lid.valid());
  EXPECT_EQ(back.eyes[0].lid.upper_follow, 0.75);
  EXPECT_EQ(back.eyes[0].lid.lower_follow, 0.25);
  EXPECT_EQ(back.eyes[0].lid.shut_past_deg, 12.5);
  EXPECT_FALSE(back.eyes[1].lid.valid());
  EXPECT_EQ(back.eyes[1].lid.upper, -1);
  // A lid without the shares follows as a real one does (0.9 and 0.3); a share out of range is
  // refused by name.
  doc["eyes"][0]["lid"].erase("upper_follow");
  doc["eyes"][0]["lid"].erase("lower_follow");
  doc["eyes"][0]["lid"].erase("shut_past_deg");
  const MuscleRig defaults = ParseMuscleRig(doc.dump(), "rig.json", 4);
  EXPECT_EQ(defaults.eyes[0].lid.upper_follow, 0.9);
  EXPECT_EQ(defaults.eyes[0].lid.lower_follow, 0.3);
  EXPECT_EQ(defaults.eyes[0].lid.shut_past_deg, 0.0) << "the margins meet as modelled";
  doc["eyes"][0]["lid"]["shut_past_deg"] = 45.0;
  try {
    ParseMuscleRig(doc.dump(), "rig.json", 4);
    ADD_FAILURE() << "a lid turning 45 degrees past the lower margin was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("lid.shut_past_deg"), std::string::npos) << e.what();
  }
  doc["eyes"][0]["lid"].erase("shut_past_deg");
  doc["eyes"][0]["lid"]["lower_follow"] = -0.5;
  try {
    ParseMuscleRig(doc.dump(), "rig.json", 4);
    ADD_FAILURE() << "a negative share was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("lid.lower_follow"), std::string::npos) << e.what();
  }
}

TEST(MuscleRigIo, SaveLoadRoundTripOfTheDefaultHeadsLids) {
  const LoadedFace head = LoadFace("default");
  ASSERT_EQ(head.face.rig.eyes.size(), 2u);
  for (const EyeSpec& e : head.face.rig.eyes) EXPECT_TRUE(e.lid.valid()) << e.name;
  EXPECT_EQ(head.face.rig.eyes[0].lid.upper, 3842);
  EXPECT_EQ(head.face.rig.eyes[0].lid.lower, 11839);
  EXPECT_EQ(head.face.rig.eyes[0].lid.inner, 4954);
  EXPECT_EQ(head.face.rig.eyes[0].lid.outer, 3008);
  EXPECT_EQ(head.face.rig.eyes[1].lid.upper, 8012);
  EXPECT_EQ(head.face.rig.eyes[1].lid.lower, 11854);
  EXPECT_EQ(head.face.rig.eyes[1].lid.inner, 6900);
  EXPECT_EQ(head.face.rig.eyes[1].lid.outer, 8846);
  const fs::path path = TestTempDir() / "muscles.json";
  SaveMuscleRig(head.face.rig, path);
  ExpectSameRig(head.face.rig, LoadMuscleRig(path, head.face.VertexCount()));
}

TEST(MuscleRigIo, ALidVertexOutsideTheMeshIsRefusedNamingTheEye) {
  auto error = [](const std::string& lid) -> std::string {
    const std::string text = R"({"format": "facecap.muscles", "version": 1, "eyes": [
      {"name": "left", "centre": [0, 0, 0], "radius": 1},
      {"name": "right", "centre": [3, 0, 0], "radius": 1, "lid": )" +
                             lid + "}]}";
    try {
      ParseMuscleRig(text, "lids.json", 4);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(error(R"({"upper": 0, "lower": 1, "inner": 2, "outer": 3})"), "");
  std::string message = error(R"({"upper": 0, "lower": 4, "inner": 2, "outer": 3})");
  ExpectHas(message, "lids.json");
  ExpectHas(message, "eye 'right'");
  ExpectHas(message, "lid.lower");
  ExpectHas(message, "outside the mesh");
  ExpectHas(error(R"({"upper": -1, "lower": 1, "inner": 2, "outer": 3})"), "lid.upper");
  ExpectHas(error(R"({"upper": 0, "lower": 1, "inner": 2})"), "lids.json.eyes[1].lid");
  ExpectHas(error(R"({"upper": 0, "lower": 1, "inner": 2})"), "outer");
  ExpectHas(error("[0, 1, 2, 3]"), "lids.json.eyes[1].lid: expected");
  ExpectHas(error(R"({"upper": 0.5, "lower": 1, "inner": 2, "outer": 3})"), "expected an integer");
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

}  // namespace
}  // namespace facecap
