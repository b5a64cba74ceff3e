// The parser fuzz targets (docs/robustness.md). Each fuzz/targets/<name>.cpp defines one target
// with FACECAP_FUZZ_TARGET(<name>) { ... } over the input bytes. The same source builds two ways:
//  - in the fuzz build (FACECAP_LIBFUZZER defined, clang, -fsanitize=fuzzer) as libFuzzer's
//    LLVMFuzzerTestOneInput of the executable fuzz_<name>;
//  - in the normal test build as a registered function that tests/fuzz_replay_test.cpp runs on
//    every file in fuzz/corpus/<name>/ and fuzz/crashes/<name>/ (so every crash found stays a
//    regression test in normal CI, under GCC and under ASan+UBSan).
//
// The property checked is the project's rule for bad input: a parser either succeeds or throws
// facecap::InputError whose message names the input. Anything else — a crash, a sanitizer
// report, another exception type, an empty or anonymous message, a document that parses but
// does not survive its own format → parse round trip — aborts (libFuzzer records it as a crash).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>

namespace facecap::fuzz {

using TargetFunction = void (*)(std::string_view data);

// Every target linked into this executable, by name (the replay test's view).
std::map<std::string, TargetFunction>& Targets();

struct Registration {
  Registration(const char* name, TargetFunction function);
};

// Prints `what` and aborts: the fuzzer's (and the replay test's) failure signal.
[[noreturn]] void Fail(const std::string& what);

// Runs `parse`; accepts success or an InputError whose message contains `source`; anything else
// fails. Returns true when `parse` succeeded.
template <typename F>
bool ParsesOrRejects(const std::string& source, F&& parse);

// A private scratch folder for the process (removed at exit) and a file written into it.
const std::filesystem::path& ScratchDir();
std::filesystem::path WriteScratch(const std::string& name, std::string_view data);

}  // namespace facecap::fuzz

#include "util/error.h"

template <typename F>
bool facecap::fuzz::ParsesOrRejects(const std::string& source, F&& parse) {
  try {
    parse();
    return true;
  } catch (const facecap::InputError& e) {
    const std::string message = e.what();
    if (message.find(source) == std::string::npos) {
      Fail("InputError that does not name the input '" + source + "': " + message);
    }
    return false;
  }
}

#ifdef FACECAP_LIBFUZZER
#define FACECAP_FUZZ_TARGET(name)                                                      \
  static void FacecapFuzz_##name(std::string_view data);                               \
  extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* bytes, std::size_t size) { \
    FacecapFuzz_##name(std::string_view(reinterpret_cast<const char*>(bytes), size));  \
    return 0;                                                                          \
  }                                                                                    \
  static void FacecapFuzz_##name(std::string_view data)
#else
#define FACECAP_FUZZ_TARGET(name)                                                                         \
  static void FacecapFuzz_##name(std::string_view data);                                                  \
  static const ::facecap::fuzz::Registration kFacecapFuzzRegistration_##name(#name, &FacecapFuzz_##name); \
  static void FacecapFuzz_##name(std::string_view data)
#endif
