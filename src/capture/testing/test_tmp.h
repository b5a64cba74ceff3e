// The folders the running test made for its files. The tests' main() (tests/test_tmp_cleanup.h)
// removes them when the test passes and keeps them when it fails, so that a CI run does not fill
// its disk with the sessions of passing tests (up to 0.7 GB each) and a
// failure still leaves its files to look at. FACECAP_KEEP_TEST_TMP=1 keeps them all.
#pragma once

#include <filesystem>
#include <vector>

// Its own namespace: a facecap::testing seen from tests written inside namespace facecap would
// hide GoogleTest's ::testing.
namespace facecap::test_tmp {

inline std::vector<std::filesystem::path>& Registered() {
  static std::vector<std::filesystem::path> dirs;
  return dirs;
}

inline void Register(const std::filesystem::path& dir) { Registered().push_back(dir); }

}  // namespace facecap::test_tmp
