// Removes the folders a test registered (capture/testing/test_tmp.h) once it has passed.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <system_error>

#include "capture/testing/test_tmp.h"

namespace facecap::test_tmp {

class RemoveTempDirsOfPassedTests : public ::testing::EmptyTestEventListener {
 public:
  void OnTestEnd(const ::testing::TestInfo& info) override {
    auto& dirs = Registered();
    const char* keep = std::getenv("FACECAP_KEEP_TEST_TMP");
    if (info.result()->Passed() && !(keep && *keep && *keep != '0')) {
      for (const auto& dir : dirs) {
        std::error_code ignored;  // a folder already gone is fine
        std::filesystem::remove_all(dir, ignored);
      }
    }
    dirs.clear();
  }
};

// Call after InitGoogleTest; GoogleTest owns the listener.
inline void InstallTempDirCleanup() {
  ::testing::UnitTest::GetInstance()->listeners().Append(new RemoveTempDirsOfPassedTests);
}

}  // namespace facecap::test_tmp
