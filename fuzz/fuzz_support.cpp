#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>

#include "fuzz_target.h"

namespace facecap::fuzz {

std::map<std::string, TargetFunction>& Targets() {
  static std::map<std::string, TargetFunction> targets;
  return targets;
}

Registration::Registration(const char* name, TargetFunction function) { Targets()[name] = function; }

void Fail(const std::string& what) {
  std::fprintf(stderr, "facecap fuzz: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

namespace {

struct Scratch {
  std::filesystem::path dir;
  Scratch() {
    // Targets that read files rewrite them for every input: in memory (/dev/shm) that costs
    // microseconds, on a disk file system (ext4 flushes a truncated-and-rewritten file on close)
    // it costs milliseconds and slows fuzzing tenfold. TMPDIR still overrides.
    const char* base = std::getenv("TMPDIR");
    std::string root = base && *base ? base : "/tmp";
    if (!(base && *base) && std::filesystem::is_directory("/dev/shm")) root = "/dev/shm";
    std::string pattern = root + "/facecap-fuzz-XXXXXX";
    if (mkdtemp(pattern.data()) == nullptr) Fail("cannot create a scratch folder " + pattern);
    dir = pattern;
  }
  ~Scratch() {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
  }
};

}  // namespace

const std::filesystem::path& ScratchDir() {
  static const Scratch scratch;
  return scratch.dir;
}

std::filesystem::path WriteScratch(const std::string& name, std::string_view data) {
  const std::filesystem::path path = ScratchDir() / name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(data.data(), static_cast<std::streamsize>(data.size()));
  out.close();
  if (!out) Fail("cannot write " + path.string());
  return path;
}

}  // namespace facecap::fuzz
