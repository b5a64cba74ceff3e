// The blend map (stream/blend_map.h): every ARKit channel, its arithmetic, coverage, bad maps.
#include "stream/blend_map.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "test_faces.h"
#include "util/error.h"

namespace facecap {
namespace {

// Every ARKit channel of the default map on the default head, one test each: the pose or preset
// that drives it (and not its other side), or, for what 13 markers cannot measure, 0 whatever the
// face does (docs/formats.md, "ARKit blendshapes").
struct ArkitCase {
  const char* blendshape;
  enum Kind { kPreset, kPose, kNone } kind;
  const char* source = "";  // preset name, or the DOF set to a bound
  double bound = 1.0;       // +1: the DOF's max, −1: its min
  double at_least = 0.0;
};

const std::vector<ArkitCase>& ArkitCases() {
  using K = ArkitCase;
  static const std::vector<ArkitCase> kCases = {{"eyeBlinkLeft", K::kPose, "blink_L", 1, 1},
                                                {"eyeLookDownLeft", K::kPose, "gaze_pitch", -1, 1},
                                                {"eyeLookInLeft", K::kPose, "gaze_yaw", 1, 1},
                                                {"eyeLookOutLeft", K::kPose, "gaze_yaw", -1, 1},
                                                {"eyeLookUpLeft", K::kPose, "gaze_pitch", 1, 1},
                                                {"eyeSquintLeft", K::kPreset, "anger", 1, 0.4},
                                                {"eyeWideLeft", K::kNone},
                                                {"eyeBlinkRight", K::kPose, "blink_R", 1, 1},
                                                {"eyeLookDownRight", K::kPose, "gaze_pitch", -1, 1},
                                                {"eyeLookInRight", K::kPose, "gaze_yaw", -1, 1},
                                                {"eyeLookOutRight", K::kPose, "gaze_yaw", 1, 1},
                                                {"eyeLookUpRight", K::kPose, "gaze_pitch", 1, 1},
                                                {"eyeSquintRight", K::kPreset, "anger", 1, 0.4},
                                                {"eyeWideRight", K::kNone},
                                                {"jawForward", K::kNone},
                                                {"jawLeft", K::kNone},
                                                {"jawRight", K::kNone},
                                                {"jawOpen", K::kPreset, "surprise", 1, 0.4},
                                                {"mouthClose", K::kNone},
                                                {"mouthFunnel", K::kPose, "orbicularis_oris", 1, 0.4},
                                                {"mouthPucker", K::kPreset, "anger", 1, 0.45},
                                                {"mouthLeft", K::kNone},
                                                {"mouthRight", K::kNone},
                                                {"mouthSmileLeft", K::kPreset, "happiness", 1, 0.9},
                                                {"mouthSmileRight", K::kPreset, "happiness", 1, 0.9},
                                                {"mouthFrownLeft", K::kPreset, "sadness", 1, 0.6},
                                                {"mouthFrownRight", K::kPreset, "sadness", 1, 0.6},
                                                {"mouthDimpleLeft", K::kNone},
                                                {"mouthDimpleRight", K::kNone},
                                                {"mouthStretchLeft", K::kNone},
                                                {"mouthStretchRight", K::kNone},
                                                {"mouthRollLower", K::kNone},
                                                {"mouthRollUpper", K::kNone},
                                                {"mouthShrugLower", K::kNone},
                                                {"mouthShrugUpper", K::kNone},
                                                {"mouthPressLeft", K::kNone},
                                                {"mouthPressRight", K::kNone},
                                                {"mouthLowerDownLeft", K::kNone},
                                                {"mouthLowerDownRight", K::kNone},
                                                {"mouthUpperUpLeft", K::kPreset, "disgust", 1, 0.9},
                                                {"mouthUpperUpRight", K::kPreset, "disgust", 1, 0.9},
                                                {"browDownLeft", K::kPreset, "anger", 1, 0.85},
                                                {"browDownRight", K::kPreset, "anger", 1, 0.85},
                                                {"browInnerUp", K::kPreset, "surprise", 1, 0.99},
                                                {"browOuterUpLeft", K::kPreset, "surprise", 1, 0.99},
                                                {"browOuterUpRight", K::kPreset, "surprise", 1, 0.99},
                                                {"cheekPuff", K::kNone},
                                                {"cheekSquintLeft", K::kPreset, "happiness", 1, 0.35},
                                                {"cheekSquintRight", K::kPreset, "happiness", 1, 0.35},
                                                {"noseSneerLeft", K::kPreset, "disgust", 1, 0.75},
                                                {"noseSneerRight", K::kPreset, "disgust", 1, 0.75},
                                                {"tongueOut", K::kNone}};
  return kCases;
}

class ArkitChannel : public ::testing::TestWithParam<int> {};

TEST_P(ArkitChannel, IsDrivenByItsPoseOrPresetOrIsZero) {
  static const LoadedFace loaded = LoadTestFace("default");
  const FaceModel& face = loaded.face;
  static const BoundBlendMap bound(LoadBlendMap(DefaultBlendMapPath()), face);
  const ArkitCase& c = ArkitCases()[static_cast<size_t>(GetParam())];
  const std::vector<std::string>& names = bound.blendshapes();
  ASSERT_EQ(names, ArkitBlendshapeNames()) << "the 52 channels in ARKit's order";
  const auto at = std::find(names.begin(), names.end(), c.blendshape);
  ASSERT_NE(at, names.end());
  const auto k = static_cast<Eigen::Index>(at - names.begin());
  // The other side's channel (Left ↔ Right), for one-sided poses.
  std::string other = c.blendshape;
  if (other.find("Left") != std::string::npos)
    other.replace(other.find("Left"), 4, "Right");
  else if (other.find("Right") != std::string::npos)
    other.replace(other.find("Right"), 5, "Left");
  const auto other_k = static_cast<Eigen::Index>(std::find(names.begin(), names.end(), other) - names.begin());

  EXPECT_EQ(bound.Evaluate(face.NeutralDofs())[k], 0.0) << "the neutral face drives nothing";
  if (c.kind == ArkitCase::kPreset) {
    const int p = loaded.presets.Index(c.source);
    ASSERT_GE(p, 0);
    EXPECT_GE(bound.Evaluate(loaded.presets.dofs[static_cast<size_t>(p)])[k], c.at_least) << c.source;
  } else if (c.kind == ArkitCase::kPose) {
    const int d = face.DofIndex(c.source);
    ASSERT_GE(d, 0);
    Eigen::VectorXd dofs = face.NeutralDofs();
    const Dof dof = face.Dofs()[static_cast<size_t>(d)];
    dofs[d] = c.bound > 0 ? dof.max : dof.min;
    const Eigen::VectorXd w = bound.Evaluate(dofs);
    EXPECT_NEAR(w[k], c.at_least, 1e-12) << c.source;
    const std::string dof_name = c.source;
    if (dof_name.size() > 2 && (dof_name.ends_with("_L") || dof_name.ends_with("_R")) && other != c.blendshape) {
      EXPECT_EQ(w[other_k], 0.0) << other << " is the other side's";
    }
  } else {
    // What 13 markers cannot measure: 0 at every preset and with any one DOF at either bound.
    for (const Eigen::VectorXd& preset : loaded.presets.dofs) EXPECT_EQ(bound.Evaluate(preset)[k], 0.0);
    const std::vector<Dof> dofs = face.Dofs();
    for (size_t d = 0; d < dofs.size(); ++d) {
      for (double v : {dofs[d].min, dofs[d].max}) {
        Eigen::VectorXd x = face.NeutralDofs();
        x[static_cast<Eigen::Index>(d)] = v;
        EXPECT_EQ(bound.Evaluate(x)[k], 0.0) << dofs[d].name;
      }
    }
  }
  // In [0, 1] whatever the DOFs (beyond their bounds too).
  std::mt19937 rng(static_cast<unsigned>(GetParam()));
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::VectorXd x(face.DofCount());
    const std::vector<Dof> dofs = face.Dofs();
    for (Eigen::Index d = 0; d < x.size(); ++d)
      x[d] = u(rng) * std::max(std::abs(dofs[static_cast<size_t>(d)].max), 1.0);
    const double w = bound.Evaluate(x)[k];
    EXPECT_GE(w, 0.0);
    EXPECT_LE(w, 1.0);
  }
}

INSTANTIATE_TEST_SUITE_P(AllFiftyTwo, ArkitChannel, ::testing::Range(0, 52), [](const auto& info) {
  return std::string(ArkitCases()[static_cast<size_t>(info.param)].blendshape);
});

TEST(BlendMap, ArkitNamesAreTheFiftyTwoOfArkitSpeltAsArkitSpellsThem) {
  const std::vector<std::string>& names = ArkitBlendshapeNames();
  EXPECT_EQ(names.size(), 52u);
  EXPECT_EQ(std::set<std::string>(names.begin(), names.end()).size(), 52u);
  ASSERT_EQ(ArkitCases().size(), 52u);
  for (size_t i = 0; i < names.size(); ++i) EXPECT_EQ(names[i], ArkitCases()[i].blendshape);
  // Every name the default map sends is one of them.
  const BlendMap map = LoadBlendMap(DefaultBlendMapPath());
  for (const auto& [dof, entries] : map.entries) {
    for (const BlendMapEntry& e : entries) EXPECT_TRUE(IsArkitBlendshape(e.blendshape)) << e.blendshape;
  }
  EXPECT_FALSE(IsArkitBlendshape("mouthSmile"));
  EXPECT_FALSE(IsArkitBlendshape("EyeBlinkLeft"));
}

// A blink drives its own side's eyeBlink fully; the orbicularis oculi's squint adds to it
// (0.3 at full contraction), clamped at 1.
TEST(BlendMap, BlinksAndTheOrbicularisOculiSumIntoEyeBlink) {
  const LoadedFace loaded = LoadTestFace("default");
  const FaceModel& face = loaded.face;
  const BoundBlendMap bound(LoadBlendMap(DefaultBlendMapPath()), face);
  const std::vector<std::string>& n = bound.blendshapes();
  const auto left = std::find(n.begin(), n.end(), "eyeBlinkLeft") - n.begin();
  const auto right = std::find(n.begin(), n.end(), "eyeBlinkRight") - n.begin();
  ASSERT_LT(left, static_cast<long>(n.size()));
  ASSERT_LT(right, static_cast<long>(n.size()));
  Eigen::VectorXd d = face.NeutralDofs();
  d[face.DofIndex("blink_L")] = 0.5;
  EXPECT_DOUBLE_EQ(bound.Evaluate(d)[left], 0.5);
  EXPECT_DOUBLE_EQ(bound.Evaluate(d)[right], 0.0);
  const int oculi = face.DofIndex("orbicularis_oculi_L");
  d[oculi] = face.Dofs()[static_cast<size_t>(oculi)].max;
  EXPECT_DOUBLE_EQ(bound.Evaluate(d)[left], 0.8);
  d[face.DofIndex("blink_L")] = 1.0;
  EXPECT_DOUBLE_EQ(bound.Evaluate(d)[left], 1.0);
}

TEST(BlendMap, NormalisesByTheDofBoundsAndClampsTheSum) {
  const LoadedFace loaded = LoadTestFace("default");
  const FaceModel& face = loaded.face;
  const BoundBlendMap bound(LoadBlendMap(DefaultBlendMapPath()), face);
  auto weight = [&](const Eigen::VectorXd& w, const std::string& name) {
    const auto& n = bound.blendshapes();
    const auto it = std::find(n.begin(), n.end(), name);
    EXPECT_NE(it, n.end()) << name;
    return it == n.end() ? -1.0 : w[it - n.begin()];
  };
  Eigen::VectorXd d = face.NeutralDofs();
  EXPECT_EQ(bound.Evaluate(d), Eigen::VectorXd::Zero(static_cast<Eigen::Index>(bound.blendshapes().size())));
  d[face.DofIndex("zygomatic_major_L")] = 5.0;  // max 10
  d[face.DofIndex("frontalis_inner_L")] = 7.0;  // all at max: 0.5 + 0.5 + 0.3 + 0.3 > 1
  d[face.DofIndex("frontalis_inner_R")] = 7.0;
  d[face.DofIndex("frontalis_major_L")] = 7.0;
  d[face.DofIndex("frontalis_major_R")] = 7.0;
  d[face.GazePitchDof()] = face.rig.gaze.pitch_min_rad / 2.0;
  const Eigen::VectorXd w = bound.Evaluate(d);
  EXPECT_DOUBLE_EQ(weight(w, "mouthSmileLeft"), 0.5);
  EXPECT_DOUBLE_EQ(weight(w, "cheekSquintLeft"), 0.2);
  EXPECT_DOUBLE_EQ(weight(w, "mouthSmileRight"), 0.0);
  EXPECT_DOUBLE_EQ(weight(w, "browInnerUp"), 1.0);
  EXPECT_DOUBLE_EQ(weight(w, "eyeLookDownLeft"), 0.5);
  EXPECT_DOUBLE_EQ(weight(w, "eyeLookUpLeft"), 0.0);
  EXPECT_TRUE((w.array() >= 0.0).all() && (w.array() <= 1.0).all());
}

TEST(BlendMap, DefaultMapCoversEveryDofOfBothFaces) {
  const BlendMap map = LoadBlendMap(DefaultBlendMapPath());
  for (const std::string name : {"default", "geoface"}) {
    const LoadedFace loaded = LoadTestFace(name);
    for (const std::string& dof : loaded.face.DofNames()) {
      EXPECT_TRUE(map.entries.count(dof)) << name << ": " << dof << " has no blendshape";
    }
    const BoundBlendMap bound(map, loaded.face);
    EXPECT_GE(bound.blendshapes().size(), 20u);
  }
}

std::string MapError(const std::string& text) {
  try {
    ParseBlendMap(text, "map.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(BlendMap, MalformedMapsAreRejectedWithTheField) {
  EXPECT_NE(MapError("{").find("map.json"), std::string::npos);
  EXPECT_NE(MapError(R"({"format":"facecap.presets","version":1,"entries":{}})").find("format"), std::string::npos);
  EXPECT_NE(MapError(R"({"format":"facecap.blendmap","version":9,"entries":{}})").find("version"), std::string::npos);
  EXPECT_NE(MapError(R"({"format":"facecap.blendmap","version":1})").find("entries"), std::string::npos);
  EXPECT_NE(MapError(R"({"format":"facecap.blendmap","version":1,"entries":[]})").find("expected an object"),
            std::string::npos);
  EXPECT_NE(MapError(R"({"format":"facecap.blendmap","version":1,"entries":{}})").find("no DOF"), std::string::npos);
  EXPECT_NE(MapError(R"({"format":"facecap.blendmap","version":1,"entries":{"jaw":3}})").find("entries.jaw"),
            std::string::npos);
  EXPECT_NE(
      MapError(R"({"format":"facecap.blendmap","version":1,"entries":{"jaw":[{"weight":1}]}})").find("blendshape"),
      std::string::npos);
  EXPECT_NE(
      MapError(R"({"format":"facecap.blendmap","version":1,"entries":{"jaw":[{"blendshape":"jawOpen","weight":"x"}]}})")
          .find("weight"),
      std::string::npos);
  const LoadedFace loaded = LoadTestFace("default");
  const BlendMap other = ParseBlendMap(
      R"({"format":"facecap.blendmap","version":1,"entries":{"nose":[{"blendshape":"a"}]}})", "other.json");
  try {
    BoundBlendMap bound(other, loaded.face);
    ADD_FAILURE() << "a map naming none of the face's DOFs was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no entry names a DOF"), std::string::npos);
  }
  EXPECT_THROW(LoadBlendMap("/nonexistent/map.json"), InputError);
}

}  // namespace
}  // namespace facecap
