// glTF export (src/gltf): the GLB's structure read back from the file, the morph targets and the
// skin evaluated from the file's own buffers against the forward model, the linearisation error
// over the presets, and the performance readers (scripts, dofs.csv) with malformed inputs.
// The Khronos validator runs separately (tests/gltf_validate.cmake, test GltfValidator.*).
#include "gltf/gltf_export.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "muscle/deformer.h"
#include "muscle/presets.h"
#include "test_faces.h"
#include "util/error.h"

namespace facecap {
namespace {

using Json = nlohmann::json;

constexpr double kFloatTolMm = 1e-3;  // float32 storage of metre coordinates (~0.1 mm heads)
constexpr double kTimeTol = 1e-5;     // seconds, float32 animation times
// Stated bounds on the glTF linearisation error over the presets (docs/formats.md). Measured
// worst cases: 1.93 mm on the default head (happiness), 4.65 mm on GeoFace (fear); skinning
// alone (muscles at 0) accounts for 0.50 / 0.64 mm, the rest is the muscles being evaluated at
// the jaw-rotated positions in the deformer but at the neutral ones in a morph target.
constexpr double kDefaultHeadBoundMm = 2.5;
constexpr double kGeoFaceBoundMm = 6.0;
// Stated bound on the lids between the corners of (blink, gaze pitch), where a viewer blends the
// chords of arcs the deformer turns along (docs/formats.md).
constexpr double kLidFollowBoundMm = 2.0;

// Reads accessor `index` as floats (tightly packed, float components only).
std::vector<float> ReadFloatAccessor(const Glb& glb, int index) {
  const Json& a = glb.json["accessors"][index];
  EXPECT_EQ(a["componentType"], 5126);
  const Json& v = glb.json["bufferViews"][a["bufferView"].get<int>()];
  const std::string type = a["type"];
  const int comps = type == "SCALAR" ? 1 : type == "VEC3" ? 3 : type == "VEC4" ? 4 : 16;
  const size_t count = a["count"].get<size_t>() * static_cast<size_t>(comps);
  const size_t offset = v["byteOffset"].get<size_t>() + a.value("byteOffset", size_t{0});
  EXPECT_LE(offset + count * 4, glb.bin.size());
  EXPECT_EQ(v["byteLength"].get<size_t>(), count * 4);
  std::vector<float> out(count);
  std::memcpy(out.data(), glb.bin.data() + offset, count * 4);
  return out;
}

Eigen::Matrix3Xd ToMatrix(const std::vector<float>& f, double scale) {
  Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(f.size() / 3));
  for (size_t i = 0; i < f.size(); ++i) m.data()[i] = f[i] * scale;
  return m;
}

struct Exported {
  LoadedFace loaded;
  Performance performance;
  Glb glb;
};

Exported ExportWithDemo(const std::string& face_name) {
  Exported e{LoadTestFace(face_name), {}, {}};
  e.performance = PerformanceFromScript(ExpressionPerformance(e.loaded.face, e.loaded.presets), e.loaded.face);
  const auto path = TestTempDir() / (face_name + ".glb");
  const GltfSummary s = ExportGltf(e.loaded, &e.performance, path);
  EXPECT_EQ(s.bytes, std::filesystem::file_size(path));
  e.glb = ReadGlb(path);
  return e;
}

class GltfFaces : public testing::TestWithParam<std::string> {};

TEST_P(GltfFaces, StructureMatchesTheFace) {
  const Exported e = ExportWithDemo(GetParam());
  const FaceModel& face = e.loaded.face;
  const Json& j = e.glb.json;
  EXPECT_EQ(j["asset"]["version"], "2.0");
  ASSERT_EQ(j["buffers"].size(), 1u);
  EXPECT_EQ(j["buffers"][0]["byteLength"].get<size_t>(), e.glb.bin.size());

  const Json& prim = j["meshes"][0]["primitives"][0];
  const Json& acc = j["accessors"];
  const auto count = [&](const Json& index) { return acc[index.get<int>()]["count"].get<int>(); };
  EXPECT_EQ(count(prim["attributes"]["POSITION"]), face.VertexCount());
  EXPECT_EQ(count(prim["attributes"]["NORMAL"]), face.VertexCount());
  EXPECT_EQ(count(prim["attributes"]["JOINTS_0"]), face.VertexCount());
  EXPECT_EQ(count(prim["attributes"]["WEIGHTS_0"]), face.VertexCount());
  EXPECT_EQ(count(prim["indices"]), 3 * face.TriangleCount());

  // One morph target per muscle DOF, then one per blink, named after the DOF; with lids and a
  // gaze, the lids' following of the gaze up and down, then per lid what following adds shut.
  std::vector<std::string> names;
  for (const Muscle& m : face.rig.muscles) names.push_back(m.name);
  for (int e = 0; e < static_cast<int>(face.rig.eyes.size()); ++e) {
    if (face.LidDof(e) >= 0) names.push_back(face.DofNames()[static_cast<size_t>(face.LidDof(e))]);
  }
  if (face.HasLids() && face.HasGaze()) {
    names.insert(names.end(), {"look_up", "look_down"});
    for (int e = 0; e < static_cast<int>(face.rig.eyes.size()); ++e) {
      if (face.LidDof(e) < 0) continue;
      const std::string blink = face.DofNames()[static_cast<size_t>(face.LidDof(e))];
      names.insert(names.end(), {blink + "_look_up", blink + "_look_down"});
    }
  }
  const int targets = static_cast<int>(names.size());
  ASSERT_GT(face.rig.muscles.size(), 0u);
  ASSERT_EQ(static_cast<int>(prim["targets"].size()), targets);
  ASSERT_EQ(static_cast<int>(j["meshes"][0]["extras"]["targetNames"].size()), targets);
  ASSERT_EQ(j["meshes"][0]["weights"].size(), static_cast<size_t>(targets));
  for (int m = 0; m < targets; ++m) {
    EXPECT_EQ(j["meshes"][0]["extras"]["targetNames"][m], names[static_cast<size_t>(m)]);
    EXPECT_EQ(count(prim["targets"][m]["POSITION"]), face.VertexCount());
  }

  // Skin: head and jaw, two inverse bind matrices; one eye node per eye.
  ASSERT_EQ(j["skins"].size(), 1u);
  EXPECT_EQ(j["skins"][0]["joints"], Json::array({0, 1}));
  EXPECT_EQ(count(j["skins"][0]["inverseBindMatrices"]), 2);
  EXPECT_EQ(j["meshes"].size(), 1 + face.rig.eyes.size());

  // Animation: one weights channel, the jaw and each eye; as long as the performance.
  ASSERT_EQ(j["animations"].size(), 1u);
  const Json& anim = j["animations"][0];
  EXPECT_EQ(anim["channels"].size(), 2 + face.rig.eyes.size());
  const int keys = static_cast<int>(e.performance.times.size());
  const double duration = e.performance.times.back() - e.performance.times.front();
  for (const Json& s : anim["samplers"]) {
    const Json& input = acc[s["input"].get<int>()];
    EXPECT_EQ(input["count"], keys);
    EXPECT_NEAR(input["max"][0].get<double>(), duration, kTimeTol);
    EXPECT_NEAR(input["min"][0].get<double>(), 0.0, kTimeTol);
  }
  const Json& weights_channel = anim["channels"][0];
  EXPECT_EQ(weights_channel["target"]["path"], "weights");
  EXPECT_EQ(count(anim["samplers"][weights_channel["sampler"].get<int>()]["output"]), keys * targets);
}

// The morph targets and skin weights as stored, evaluated like a viewer does, reproduce the
// forward model exactly (to float rounding) at the neutral jaw: the model is linear in k there.
// The blinks' targets (after the muscles') hold the lids shut with the muscles relaxed.
TEST_P(GltfFaces, MorphTargetsFromTheFileReproduceTheDeformerAtNeutralJaw) {
  const Exported e = ExportWithDemo(GetParam());
  const FaceModel& face = e.loaded.face;
  const double to_units = 1000.0 / face.mm_per_unit;
  const Json& prim = e.glb.json["meshes"][0]["primitives"][0];
  const Eigen::Matrix3Xd base = ToMatrix(ReadFloatAccessor(e.glb, prim["attributes"]["POSITION"]), to_units);
  std::vector<Eigen::Matrix3Xd> targets;
  for (const Json& t : prim["targets"]) targets.push_back(ToMatrix(ReadFloatAccessor(e.glb, t["POSITION"]), to_units));

  FaceDeformer deformer(&face);
  Eigen::Matrix3Xd truth;
  int checked = 0;
  for (size_t i = 0; i < e.loaded.presets.names.size(); ++i) {
    Eigen::VectorXd dofs = e.loaded.presets.dofs[i];
    dofs[face.JawDof()] = 0.0;
    deformer.Deform(dofs, &truth);
    Eigen::Matrix3Xd gltf = base;
    for (size_t m = 0; m < face.rig.muscles.size(); ++m) {
      gltf += dofs[static_cast<Eigen::Index>(m)] / face.rig.muscles[m].max * targets[m];
    }
    const double worst_mm = (gltf - truth).colwise().norm().maxCoeff() * face.mm_per_unit;
    EXPECT_LT(worst_mm, kFloatTolMm) << e.loaded.presets.names[i];
    ++checked;
  }
  EXPECT_EQ(checked, 7);
  ASSERT_EQ(targets.size(), MorphChannels(face).size());
  for (int e = 0, t = static_cast<int>(face.rig.muscles.size()); e < static_cast<int>(face.rig.eyes.size()); ++e) {
    if (face.LidDof(e) < 0) continue;
    Eigen::VectorXd shut = face.NeutralDofs();
    shut[face.LidDof(e)] = 1.0;
    deformer.Deform(shut, &truth);
    const double worst_mm =
        (base + targets[static_cast<size_t>(t)] - truth).colwise().norm().maxCoeff() * face.mm_per_unit;
    EXPECT_LT(worst_mm, kFloatTolMm) << face.rig.eyes[e].name << " shut";
    EXPECT_GT(targets[static_cast<size_t>(t)].colwise().norm().maxCoeff() * face.mm_per_unit, 3.0);
    ++t;
  }

  // Skin weights are the jaw weights.
  const std::vector<float> w = ReadFloatAccessor(e.glb, prim["attributes"]["WEIGHTS_0"]);
  for (int v = 0; v < face.VertexCount(); ++v) {
    ASSERT_NEAR(w[static_cast<size_t>(v) * 4 + 1], face.jaw_weights[static_cast<size_t>(v)], 1e-6);
    ASSERT_NEAR(w[static_cast<size_t>(v) * 4] + w[static_cast<size_t>(v) * 4 + 1], 1.0, 1e-6);
  }
}

// The jaw rotation keys are the performance's jaw angles about the face's jaw axis.
TEST_P(GltfFaces, JawKeysAreThePerformanceJawAngles) {
  const Exported e = ExportWithDemo(GetParam());
  const FaceModel& face = e.loaded.face;
  const Json& anim = e.glb.json["animations"][0];
  const Json& jaw_channel = anim["channels"][1];
  ASSERT_EQ(jaw_channel["target"]["node"], 1);
  const std::vector<float> q = ReadFloatAccessor(e.glb, anim["samplers"][jaw_channel["sampler"].get<int>()]["output"]);
  ASSERT_EQ(q.size(), 4 * e.performance.times.size());
  double max_theta = 0.0;
  for (size_t i = 0; i < e.performance.times.size(); ++i) {
    const double theta = e.performance.dofs[i][face.JawDof()];
    const double half =
        std::atan2(Eigen::Vector3d(q[4 * i], q[4 * i + 1], q[4 * i + 2]).dot(face.rig.jaw.axis), q[4 * i + 3]);
    EXPECT_NEAR(2.0 * half, theta, 1e-6) << "key " << i;
    max_theta = std::max(max_theta, theta);
  }
  EXPECT_GT(max_theta, 0.1);  // the demo opens the jaw (surprise)
}

// The lids follow the gaze in the file as in the forward model: from the file's own buffers and
// weight channel, the face at every corner of (blink per eye, gaze pitch) is the deformer's to
// float rounding, and between the corners (the viewer blends chords of the lids' arcs) within
// kLidFollowBoundMm. The weights of the performance follow MorphChannel for every key.
TEST(GltfLids, FollowTheGazeFromTheFilesOwnBuffers) {
  const Exported e = ExportWithDemo("default");
  const FaceModel& face = e.loaded.face;
  ASSERT_TRUE(face.HasLids() && face.HasGaze());
  const double to_units = 1000.0 / face.mm_per_unit;
  const Json& prim = e.glb.json["meshes"][0]["primitives"][0];
  const Eigen::Matrix3Xd base = ToMatrix(ReadFloatAccessor(e.glb, prim["attributes"]["POSITION"]), to_units);
  std::vector<Eigen::Matrix3Xd> targets;
  for (const Json& t : prim["targets"]) targets.push_back(ToMatrix(ReadFloatAccessor(e.glb, t["POSITION"]), to_units));
  const std::vector<MorphChannel> channels = MorphChannels(face);
  ASSERT_EQ(targets.size(), channels.size());

  FaceDeformer deformer(&face);
  const Dof pitch = face.Dofs()[static_cast<size_t>(face.GazePitchDof())];
  const int left = face.LidDof(0), right = face.LidDof(1);
  Eigen::Matrix3Xd truth;
  const auto worst_mm = [&](double b_left, double b_right, double psi) {
    Eigen::VectorXd dofs = face.NeutralDofs();
    dofs[left] = b_left, dofs[right] = b_right, dofs[face.GazePitchDof()] = psi;
    deformer.Deform(dofs, &truth);
    Eigen::Matrix3Xd gltf = base;
    for (size_t t = 0; t < targets.size(); ++t) gltf += channels[t].Weight(dofs) * targets[t];
    return (gltf - truth).colwise().norm().maxCoeff() * face.mm_per_unit;
  };
  double between = 0.0;
  for (const double psi : {pitch.min, 0.0, pitch.max}) {
    for (const double bl : {0.0, 1.0}) {
      for (const double br : {0.0, 1.0}) {
        EXPECT_LT(worst_mm(bl, br, psi), kFloatTolMm) << "blinks " << bl << ", " << br << ", pitch " << psi;
      }
    }
    between = std::max({between, worst_mm(0.5, 0.0, 0.5 * psi), worst_mm(0.5, 1.0, psi), worst_mm(0.0, 0.5, psi)});
  }
  std::cout << "lids between the corners: worst " << between << " mm; half blink, level gaze "
            << worst_mm(0.5, 0.5, 0.0) << " mm; open, half down " << worst_mm(0.0, 0.0, 0.5 * pitch.min)
            << " mm; half blink, far down " << worst_mm(0.5, 0.5, pitch.min) << " mm; half blink, far up "
            << worst_mm(0.5, 0.5, pitch.max) << " mm; lids still (look_down's largest move) "
            << targets[face.rig.muscles.size() + 3].colwise().norm().maxCoeff() * face.mm_per_unit << " mm\n";
  EXPECT_LT(between, kLidFollowBoundMm);
  // The lids do move with the gaze (a still lid would pass the corners' test only by luck).
  EXPECT_GT(targets[static_cast<size_t>(face.rig.muscles.size()) + 2].colwise().norm().maxCoeff() * face.mm_per_unit,
            2.0);

  const Json& anim = e.glb.json["animations"][0];
  const Json& wc = anim["channels"][0];
  const std::vector<float> w = ReadFloatAccessor(e.glb, anim["samplers"][wc["sampler"].get<int>()]["output"]);
  ASSERT_EQ(w.size(), e.performance.times.size() * channels.size());
  for (size_t i = 0; i < e.performance.times.size(); ++i) {
    const Eigen::VectorXd d = face.ClampDofs(e.performance.dofs[i]);
    for (size_t c = 0; c < channels.size(); ++c) {
      ASSERT_NEAR(w[i * channels.size() + c], channels[c].Weight(d), 1e-6) << channels[c].name << " key " << i;
    }
  }
}

// A viewer's face (GltfPoseModel) against the deformer with the eyes looking far down, shut and open.
TEST(GltfLids, PoseModelFollowsTheGaze) {
  const LoadedFace loaded = LoadTestFace("default");
  const FaceModel& face = loaded.face;
  FaceDeformer deformer(&face);
  const GltfPoseModel pose(face);
  Eigen::Matrix3Xd truth, gltf;
  for (const double b : {0.0, 0.3, 1.0}) {
    Eigen::VectorXd dofs = face.NeutralDofs();
    dofs[face.GazePitchDof()] = face.Dofs()[static_cast<size_t>(face.GazePitchDof())].min;
    dofs[face.LidDof(0)] = dofs[face.LidDof(1)] = b;
    deformer.Deform(dofs, &truth);
    pose.Pose(dofs, &gltf);
    EXPECT_LT((gltf - truth).colwise().norm().maxCoeff() * face.mm_per_unit, kLidFollowBoundMm) << "blink " << b;
  }
}

TEST_P(GltfFaces, LinearisationErrorOverThePresetsIsWithinTheStatedBound) {
  const LoadedFace loaded = LoadTestFace(GetParam());
  const LinearisationError e = MeasureGltfLinearisation(loaded);
  std::cout << GetParam() << ": glTF linearisation max " << e.max_mm << " mm (" << e.worst_preset << "), rms "
            << e.rms_mm << " mm, jaw alone " << e.jaw_only_max_mm << " mm\n";
  EXPECT_LT(e.max_mm, GetParam() == "default" ? kDefaultHeadBoundMm : kGeoFaceBoundMm);
  EXPECT_LE(e.jaw_only_max_mm, e.max_mm);
  // Not zero: the presets open the jaw, where the viewer's morph-then-skin differs.
  EXPECT_GT(e.max_mm, 1e-4);
}

INSTANTIATE_TEST_SUITE_P(Faces, GltfFaces, testing::Values("default", "geoface"));

TEST(GltfExport, FaceWithoutAPerformanceHasNoAnimation) {
  const LoadedFace loaded = LoadTestFace("default");
  GltfSummary s;
  const Glb glb = ParseGlb(BuildGlb(loaded.face, nullptr, {}, &s), "mem");
  EXPECT_FALSE(glb.json.contains("animations"));
  EXPECT_EQ(s.keyframes, 0);
  EXPECT_EQ(s.morph_targets, 29);  // 21 muscles, two blinks, two looks, and each blink's two looks
}

TEST(GltfExport, StepScriptKeepsItsKeysAndStepSampler) {
  const LoadedFace loaded = LoadTestFace("default");
  Script script;
  script.interpolation = Interpolation::kStep;
  script.dof_names = {"jaw", "zygomatic_major_L"};
  script.AddKey(2.0, Eigen::Vector2d(0.1, 5.0));
  script.AddKey(2.5, Eigen::Vector2d(0.2, 10.0));
  script.AddKey(4.0, Eigen::Vector2d(0.0, 0.0));
  const Performance p = PerformanceFromScript(script, loaded.face);
  ASSERT_EQ(p.times.size(), 3u);
  const Glb glb = ParseGlb(BuildGlb(loaded.face, &p, {}), "mem");
  const Json& sampler = glb.json["animations"][0]["samplers"][0];
  EXPECT_EQ(sampler["interpolation"], "STEP");
  const std::vector<float> times = ReadFloatAccessor(glb, sampler["input"]);
  EXPECT_EQ(times, (std::vector<float>{0.0f, 0.5f, 2.0f}));
  const std::vector<float> w = ReadFloatAccessor(glb, sampler["output"]);
  ASSERT_EQ(w.size(), 3u * 29u);  // per key: 21 muscles, blink_L and blink_R, then the six looks
  EXPECT_FLOAT_EQ(w[0], 0.5f);    // zygomatic_major_L 5 of max 10
  EXPECT_FLOAT_EQ(w[29], 1.0f);
  EXPECT_FLOAT_EQ(w[1], 0.0f);   // zygomatic_major_R not in the script
  EXPECT_FLOAT_EQ(w[21], 0.0f);  // the lids open
}

TEST(GltfExport, CubicScriptIsResampledAtItsFps) {
  const LoadedFace loaded = LoadTestFace("default");
  Script script;
  script.fps = 10.0;
  script.interpolation = Interpolation::kCubic;
  script.dof_names = {"jaw"};
  script.AddKey(0.0, Eigen::VectorXd::Constant(1, 0.0));
  script.AddKey(1.0, Eigen::VectorXd::Constant(1, 0.3));
  script.AddKey(1.95, Eigen::VectorXd::Constant(1, 0.1));
  const Performance p = PerformanceFromScript(script, loaded.face);
  EXPECT_EQ(p.interpolation, Interpolation::kLinear);
  ASSERT_EQ(p.times.size(), 21u);  // 0, 0.1 … 1.9, then the last key 1.95
  EXPECT_DOUBLE_EQ(p.times.back(), 1.95);
  const std::vector<int> mapping = MapScriptDofs(script, loaded.face.DofNames());
  for (size_t i = 0; i < p.times.size(); ++i) {
    EXPECT_NEAR(p.dofs[i][loaded.face.JawDof()], script.Sample(p.times[i])[0], 1e-12);
  }
}

TEST(GltfExport, DofsCsvRoundTrip) {
  const LoadedFace loaded = LoadTestFace("geoface");
  const FaceModel& face = loaded.face;
  std::ostringstream csv;
  csv.precision(17);
  csv << "frame,time_s";
  for (const std::string& n : face.DofNames()) csv << "," << n;
  csv << ",ik_residual_mm\n";
  std::vector<Eigen::VectorXd> rows;
  for (int f = 0; f < 4; ++f) {
    Eigen::VectorXd d = face.NeutralDofs();
    d[0] = 0.05 * f;
    d[face.JawDof()] = 0.02 * f;
    rows.push_back(d);
    csv << f << "," << 100.0 + f / 30.0;
    for (Eigen::Index k = 0; k < d.size(); ++k) csv << "," << d[k];
    csv << ",0.3\n";
  }
  const Performance p = ParseDofsCsv(csv.str(), "dofs.csv", face);
  ASSERT_EQ(p.times.size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_DOUBLE_EQ(p.times[i], 100.0 + static_cast<double>(i) / 30.0);
    EXPECT_TRUE(p.dofs[i].isApprox(rows[i])) << i;
  }
  // Times are shifted to start at 0 in the file.
  const Glb glb = ParseGlb(BuildGlb(face, &p, {}), "mem");
  const std::vector<float> t = ReadFloatAccessor(glb, glb.json["animations"][0]["samplers"][0]["input"]);
  EXPECT_FLOAT_EQ(t.front(), 0.0f);
  EXPECT_NEAR(t.back(), 0.1, kTimeTol);
}

std::string CsvError(const std::string& text) {
  const LoadedFace loaded = LoadTestFace("default");
  try {
    ParseDofsCsv(text, "bad.csv", loaded.face);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(GltfExport, MalformedDofsCsvIsRejectedWithTheLine) {
  EXPECT_NE(CsvError("").find("empty file"), std::string::npos);
  EXPECT_NE(CsvError("frame,jaw\n0,0.1\n").find("no 'time_s' column"), std::string::npos);
  EXPECT_NE(CsvError("frame,time_s,nose_wiggle\n").find("nose_wiggle"), std::string::npos);
  EXPECT_NE(CsvError("frame,time_s,jaw\n").find("no data rows"), std::string::npos);
  EXPECT_NE(CsvError("frame,time_s,jaw\n0,0,0.1\n1,0,0.2\n").find("bad.csv:3: time_s"), std::string::npos);
  EXPECT_NE(CsvError("frame,time_s,jaw\n0,0,abc\n").find("bad.csv:2: column 'jaw': 'abc'"), std::string::npos);
  EXPECT_NE(CsvError("frame,time_s,jaw\n0,0\n").find("expected 3 fields"), std::string::npos);
  EXPECT_NE(CsvError("frame,time_s,jaw\n0,0,nan\n").find("finite"), std::string::npos);
}

TEST(GltfExport, PerformanceThatDoesNotFitTheFaceIsRejected) {
  const LoadedFace loaded = LoadTestFace("default");
  Performance p;
  p.source = "perf";
  p.times = {0.0, 1.0};
  p.dofs = {Eigen::VectorXd::Zero(3), Eigen::VectorXd::Zero(3)};
  EXPECT_THROW(BuildGlb(loaded.face, &p, {}), InputError);
  p.dofs = {loaded.face.NeutralDofs(), loaded.face.NeutralDofs()};
  p.times = {1.0, 1.0};
  EXPECT_THROW(BuildGlb(loaded.face, &p, {}), InputError);
  p.times.clear();
  p.dofs.clear();
  EXPECT_THROW(BuildGlb(loaded.face, &p, {}), InputError);
  Script script;
  script.dof_names = {"not_a_dof"};
  script.AddKey(0.0, Eigen::VectorXd::Zero(1));
  EXPECT_THROW(PerformanceFromScript(script, loaded.face), InputError);
}

TEST(GltfExport, MalformedGlbIsRejected) {
  const LoadedFace loaded = LoadTestFace("geoface");
  std::vector<std::uint8_t> good = BuildGlb(loaded.face, nullptr, {});
  EXPECT_NO_THROW(ParseGlb(good, "ok"));
  EXPECT_THROW(ParseGlb({1, 2, 3}, "short"), InputError);
  std::vector<std::uint8_t> bad = good;
  bad[0] = 'x';
  EXPECT_THROW(ParseGlb(bad, "magic"), InputError);
  bad = good;
  bad.pop_back();
  EXPECT_THROW(ParseGlb(bad, "truncated"), InputError);
  bad = good;
  bad[20] = '#';  // first byte of the JSON chunk
  EXPECT_THROW(ParseGlb(bad, "json"), InputError);
}

TEST(GltfExport, UnwritableOutputIsAnInputError) {
  const LoadedFace loaded = LoadTestFace("geoface");
  EXPECT_THROW(ExportGltf(loaded, nullptr, "/nonexistent-dir/x/face.glb"), InputError);
}

}  // namespace
}  // namespace facecap
