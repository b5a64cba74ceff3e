// Replays every seed (fuzz/corpus/<target>/) and every crash the fuzzers found
// (fuzz/crashes/<target>/) through the same target code libFuzzer runs (fuzz/targets/*.cpp),
// here built with the normal compiler and, in the sanitizer stage, under ASan+UBSan. A target
// aborts (failing this test) on anything but success or a clear InputError, so each crash file
// stays a regression test. tests/fuzz_regression_test.cpp checks the message of each crash.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>

#include "fuzz_target.h"

namespace facecap::fuzz {
namespace {

const std::filesystem::path kFuzzDir = FACECAP_FUZZ_DIR;

std::vector<std::filesystem::path> FilesIn(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> files;
  if (!std::filesystem::is_directory(dir)) return files;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.is_regular_file() && entry.path().filename().string()[0] != '.') {
      files.push_back(entry.path());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string Contents(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(FuzzReplay, EveryTargetHasASeedCorpusAndEveryCorpusATarget) {
  ASSERT_GE(Targets().size(), 7U);
  std::set<std::string> dirs;
  for (const auto& entry : std::filesystem::directory_iterator(kFuzzDir / "corpus")) {
    dirs.insert(entry.path().filename().string());
  }
  for (const auto& [name, function] : Targets()) {
    EXPECT_TRUE(dirs.count(name)) << "no seed corpus fuzz/corpus/" << name;
    EXPECT_FALSE(FilesIn(kFuzzDir / "corpus" / name).empty()) << "empty corpus for " << name;
  }
  for (const std::string& dir : dirs) {
    EXPECT_TRUE(Targets().count(dir)) << "fuzz/corpus/" << dir << " has no target";
  }
}

TEST(FuzzReplay, EveryCorpusAndCrashFileIsAcceptedOrRejectedClearly) {
  int replayed = 0;
  for (const auto& [name, function] : Targets()) {
    for (const char* kind : {"corpus", "crashes"}) {
      for (const auto& file : FilesIn(kFuzzDir / kind / name)) {
        // Printed first: if the target aborts, the log names the file.
        std::fprintf(stderr, "replaying %s\n", file.string().c_str());
        function(Contents(file));
        ++replayed;
      }
    }
  }
  EXPECT_GE(replayed, 7);
}

}  // namespace
}  // namespace facecap::fuzz
