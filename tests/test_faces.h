// Shared test helpers: where the GeoFace data is, loading the test faces, a temp folder.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <string>

#include "capture/testing/test_tmp.h"
#include "muscle/face_io.h"
#include "util/error.h"

namespace facecap {

// FACECAP_GEOFACE_DIR when set, else ../shared/geoface beside the repository.
inline std::filesystem::path GeoFaceTestDir() {
  if (const char* env = std::getenv("FACECAP_GEOFACE_DIR"); env && *env) return env;
  return FACECAP_GEOFACE_DEFAULT_DIR;
}

// Whether GeoFace's three files are in `dir`, with a message naming the missing one and
// FACECAP_GEOFACE_DIR (for ASSERT_TRUE, so that a test fails rather than skips).
inline ::testing::AssertionResult HaveGeoFaceData(const std::filesystem::path& dir = GeoFaceTestDir()) {
  for (const char* file : {"faceline.dat", "index.dat", "muscle.dat"}) {
    if (!std::filesystem::exists(dir / file)) {
      return ::testing::AssertionFailure()
             << "GeoFace data not found: " << (dir / file).string()
             << " is missing. Set FACECAP_GEOFACE_DIR to the folder holding faceline.dat, index.dat and muscle.dat.";
    }
  }
  return ::testing::AssertionSuccess();
}

// Fails the calling test (not skips) with a message naming FACECAP_GEOFACE_DIR when absent.
inline void RequireGeoFace() {
  const auto dir = GeoFaceTestDir();
  ASSERT_TRUE(std::filesystem::exists(dir / "faceline.dat"))
      << "GeoFace data not found in " << dir.string()
      << "; set FACECAP_GEOFACE_DIR to the folder holding faceline.dat, index.dat, muscle.dat";
}

// "geoface" (from GeoFaceTestDir) or any LoadFace spec.
inline LoadedFace LoadTestFace(const std::string& name) {
  if (name == "geoface") {
    const auto dir = GeoFaceTestDir();
    if (!std::filesystem::exists(dir / "faceline.dat")) {
      ADD_FAILURE() << "GeoFace data not found in " << dir.string()
                    << "; set FACECAP_GEOFACE_DIR to the folder holding the GeoFace files";
    }
    return LoadFace("geoface:" + dir.string());
  }
  return LoadFace(name);
}

// A fresh folder for the current test under FACECAP_TEST_TMPDIR (or the system temp dir).
inline std::filesystem::path TestTempDir() {
  std::filesystem::path base = std::filesystem::temp_directory_path() / "facecap_tests";
  if (const char* env = std::getenv("FACECAP_TEST_TMPDIR"); env && *env) base = env;
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "test";
  for (char& c : name) {
    if (c == '/') c = '_';
  }
  const auto dir = base / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  test_tmp::Register(dir);
  return dir;
}

struct CachedFace {
  std::unique_ptr<LoadedFace> loaded;
  std::string error;
};

// Faces are loaded once per test program; a failure is remembered and reported by every test.
inline const CachedFace& GetFace(const std::string& name) {
  static std::map<std::string, CachedFace> cache;
  auto it = cache.find(name);
  if (it != cache.end()) return it->second;
  CachedFace& c = cache[name];
  try {
    const std::string spec = name == "geoface" ? "geoface:" + GeoFaceTestDir().string() : name;
    c.loaded = std::make_unique<LoadedFace>(LoadFace(spec));
  } catch (const InputError& e) {
    c.error = std::string("cannot load face '") + name + "': " + e.what();
    if (name == "default") c.error += " (the default head asset assets/faces/default is missing?)";
    if (name == "geoface") c.error += " (set FACECAP_GEOFACE_DIR to the GeoFace data folder)";
  }
  return c;
}

}  // namespace facecap
