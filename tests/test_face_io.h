// Shared helpers of the face file tests (muscle/face_io.h): a temp folder, comparing rigs, a tiny face asset.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <string>

#include "capture/testing/test_tmp.h"
#include "muscle/face_io.h"
#include "util/file_util.h"

namespace facecap {
namespace {

namespace fs = std::filesystem;

inline constexpr double kTol = 1e-12;         // values through degrees/radians and normalisation
inline constexpr double kPositionTol = 1e-6;  // positions through OBJ text
inline constexpr double kPi = std::numbers::pi;

// A fresh folder for this test under FACECAP_TEST_TMPDIR (or the system's temporary folder).
inline fs::path TestTempDir(const std::string& suffix = "") {
  fs::path base = fs::temp_directory_path();
  if (const char* env = std::getenv("FACECAP_TEST_TMPDIR"); env && *env) base = env;
  const auto* info = testing::UnitTest::GetInstance()->current_test_info();
  const fs::path dir = base / (std::string("face_io_test_") + info->test_suite_name() + "_" + info->name() + suffix);
  fs::remove_all(dir);
  fs::create_directories(dir);
  facecap::test_tmp::Register(dir);
  return dir;
}

inline void ExpectHas(const std::string& message, const std::string& part) {
  EXPECT_NE(message.find(part), std::string::npos) << "'" << part << "' not in: " << message;
}

inline std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const size_t pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << "'" << from << "' not in the template";
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

// ---------------------------------------------------------------------------------------------
// Comparisons.

inline void ExpectSameMuscle(const Muscle& a, const Muscle& b) {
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

inline void ExpectSameRig(const MuscleRig& a, const MuscleRig& b) {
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
    EXPECT_EQ(a.eyes[i].lid.upper, b.eyes[i].lid.upper);
    EXPECT_EQ(a.eyes[i].lid.lower, b.eyes[i].lid.lower);
    EXPECT_EQ(a.eyes[i].lid.inner, b.eyes[i].lid.inner);
    EXPECT_EQ(a.eyes[i].lid.outer, b.eyes[i].lid.outer);
    EXPECT_EQ(a.eyes[i].lid.upper_follow, b.eyes[i].lid.upper_follow);
    EXPECT_EQ(a.eyes[i].lid.lower_follow, b.eyes[i].lid.lower_follow);
  }
  ASSERT_EQ(a.markers.size(), b.markers.size());
  for (size_t i = 0; i < a.markers.size(); ++i) {
    EXPECT_EQ(a.markers[i].name, b.markers[i].name);
    EXPECT_EQ(a.markers[i].vertex, b.markers[i].vertex);
    EXPECT_EQ(a.markers[i].role, b.markers[i].role);
  }
}

// ---------------------------------------------------------------------------------------------
// Malformed files. A small valid asset (a square of two triangles) and, per case, one defect.

inline constexpr const char* kMesh = "v 0 0 0\nv 10 0 0\nv 10 10 0\nv 0 10 0\nf 1 2 3\nf 1 3 4\n";

inline constexpr const char* kFace = R"({
  "format": "facecap.face", "version": 1,
  "name": "tiny", "units": "mm", "mm_per_unit": 1.0,
  "mesh": "mesh.obj",
  "jaw_weights": [0.0, 0.0, 1.0, 1.0],
  "landmarks": {"nasion": 0},
  "muscles": "muscles.json",
  "presets": "presets.json"
})";

inline constexpr const char* kMuscles = R"({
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

inline constexpr const char* kPresets = R"({
  "format": "facecap.presets", "version": 1,
  "presets": {"neutral": {}, "happiness": {"m1": 1.0, "jaw": 0.1}}
})";

inline fs::path WriteTinyAsset(const fs::path& dir, const std::string& face, const std::string& muscles,
                               const std::string& presets) {
  fs::create_directories(dir);
  WriteFileAtomic(dir / "mesh.obj", kMesh);
  WriteFileAtomic(dir / "face.json", face);
  WriteFileAtomic(dir / "muscles.json", muscles);
  WriteFileAtomic(dir / "presets.json", presets);
  return dir;
}

}  // namespace
}  // namespace facecap
