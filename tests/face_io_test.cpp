// Tests of face asset loading and saving (muscle/face_io.h, docs/formats.md): the face asset round
// trip, every malformed face/muscles/presets file gives an InputError naming the file and the field,
// bare meshes load as faces without muscles (the muscles file: muscle_rig_io_test.cpp).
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

namespace facecap {
namespace {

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

}  // namespace
}  // namespace facecap
