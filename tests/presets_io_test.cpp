// Tests of the expression presets file (muscle/face_io.h, docs/formats.md): messages and the save/load round trip.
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
