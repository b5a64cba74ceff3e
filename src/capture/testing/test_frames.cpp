#include "capture/testing/test_frames.h"

#include "capture/testing/test_tmp.h"

#include <unistd.h>

#include <cstdlib>

namespace facecap::testing {

StereoFrame MakeTestFrame(std::uint64_t sequence, PixelFormat format, int width, int height, std::uint32_t seed) {
  StereoFrame f;
  f.sequence = sequence;
  CameraFrame* cams[2] = {&f.left, &f.right};
  for (int k = 0; k < 2; ++k) {
    cams[k]->image = Image(width, height, format);
    std::uint64_t state = (static_cast<std::uint64_t>(seed) << 40) ^ (sequence << 1) ^ static_cast<std::uint64_t>(k);
    for (auto& b : cams[k]->image.data) {
      state = state * 6364136223846793005ULL + 1442695040888963407ULL;
      b = static_cast<std::uint8_t>(state >> 56);
    }
    cams[k]->timestamp_ns =
        5'000'000'000LL + static_cast<std::int64_t>(sequence) * 33'333'333LL + (k == 1 ? 1'234'567 : 0);
    cams[k]->sequence = 100 + sequence * 2 + static_cast<std::uint64_t>(k);
  }
  return f;
}

bool SameFrame(const StereoFrame& a, const StereoFrame& b, std::string* why) {
  auto say = [&](const std::string& s) {
    if (why) *why = s;
    return false;
  };
  if (a.sequence != b.sequence)
    return say("pair sequence " + std::to_string(a.sequence) + " vs " + std::to_string(b.sequence));
  const CameraFrame* ca[2] = {&a.left, &a.right};
  const CameraFrame* cb[2] = {&b.left, &b.right};
  for (int k = 0; k < 2; ++k) {
    const std::string side = k == 0 ? "left " : "right ";
    if (ca[k]->timestamp_ns != cb[k]->timestamp_ns) return say(side + "timestamp differs");
    if (ca[k]->sequence != cb[k]->sequence) return say(side + "sequence differs");
    const Image& x = ca[k]->image;
    const Image& y = cb[k]->image;
    if (x.width != y.width || x.height != y.height || x.format != y.format || x.stride != y.stride) {
      return say(side + "image geometry differs");
    }
    if (x.data != y.data) return say(side + "image bytes differ");
  }
  return true;
}

std::filesystem::path FreshTempDir(const std::string& name) {
  const char* base = std::getenv("FACECAP_TEST_TMPDIR");
  std::filesystem::path dir = base && *base ? std::filesystem::path(base) : std::filesystem::temp_directory_path();
  dir /= "capture_tests";
  dir /= name + "_" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  test_tmp::Register(dir);
  return dir;
}

}  // namespace facecap::testing
