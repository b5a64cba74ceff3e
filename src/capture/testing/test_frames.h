// Helpers for capture and session tests: deterministic synthetic stereo frames, frame
// comparison that says what differs, and a fresh temporary folder per test.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "capture/frame.h"

namespace facecap::testing {

// A pair whose pixels, timestamps and camera sequences are a pure function of the arguments.
StereoFrame MakeTestFrame(std::uint64_t sequence, PixelFormat format = PixelFormat::kYuyv, int width = 64,
                          int height = 48, std::uint32_t seed = 1);

// True when images (size, format, stride, bytes), timestamps and sequences are identical;
// otherwise `why` says the first difference.
bool SameFrame(const StereoFrame& a, const StereoFrame& b, std::string* why = nullptr);

// An empty folder under $FACECAP_TEST_TMPDIR (or the system temp folder), unique to `name`
// and the process; removed first if it exists.
std::filesystem::path FreshTempDir(const std::string& name);

}  // namespace facecap::testing
