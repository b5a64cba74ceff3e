// Small file helpers: whole-file reads with clear errors and crash-safe writes.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace facecap {

// Reads a whole file; throws InputError naming the path when it cannot be opened or read.
std::string ReadTextFile(const std::filesystem::path& path);

// Writes `contents` to `path` so that a crash or a full disk never leaves a half-written file:
// writes a temporary file beside it, flushes it to disk, then renames it over `path`.
// Throws InputError naming the path and the system's reason on any failure (the old file, if
// any, is left as it was).
void WriteFileAtomic(const std::filesystem::path& path, std::string_view contents);

}  // namespace facecap
