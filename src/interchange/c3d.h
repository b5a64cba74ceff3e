// C3D (https://www.c3d.org), the binary file of optical motion-capture systems: a 512-byte header,
// a parameter section of groups and typed parameters, and a data section of frames of 3-D points
// (X, Y, Z and a residual/camera word) with interleaved analog samples.
//
// Hand-written: Debian packages no C3D library (ezc3d, btk are not in Debian 12), and the subset
// facecap needs is small. Read: the three processor types (byte 4 of the parameter header: 84
// Intel/PC, 85 DEC with VAX floats, 86 SGI/MIPS big-endian); written: Intel. 16-bit integer storage
// (POINT:SCALE > 0, coordinates × SCALE) and float storage (SCALE < 0); the fourth word's low byte
// × |SCALE| is the residual and a negative word marks an invalid sample; analog samples are
// skipped; POINT:USED, RATE, SCALE, DATA_START, FRAMES, LABELS (+ LABELS2), UNITS; frame counts
// above 65535 through TRIAL:ACTUAL_START_FIELD / ACTUAL_END_FIELD. Every offset and count read
// from the file is bounds-checked before use: any bytes give either trajectories or an InputError.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "interchange/marker_trajectories.h"

namespace facecap {

enum class C3dStorage { kFloat, kInt16 };

struct C3dWriteOptions {
  C3dStorage storage = C3dStorage::kFloat;
  std::string units = "mm";  // POINT:UNITS; coordinates are converted from mm
};

// A parameter as stored: type −1 (char), 1 (byte), 2 (int16), 4 (float); dimensions; raw bytes
// (in the file's processor format).
struct C3dParameter {
  int type = 0;
  int processor = 84;  // how its numbers are encoded (84 Intel, 85 DEC, 86 MIPS)
  std::vector<int> dims;
  std::vector<std::uint8_t> data;
  std::string description;
  // Values as numbers (any numeric type) / as strings (char arrays: dims[0] is the length).
  std::vector<double> Numbers() const;
  std::vector<std::string> Strings() const;  // trailing spaces and NULs trimmed
};

// What a C3D file holds beyond the trajectories (for inspection and tests).
struct C3dInfo {
  int processor = 0;  // 84 Intel, 85 DEC, 86 MIPS
  C3dStorage storage = C3dStorage::kFloat;
  double scale = 0.0;  // POINT:SCALE
  int first_frame = 1;
  int analog_per_frame = 0;  // analog values per 3-D frame (all channels)
  int data_start_block = 0;
  std::map<std::string, C3dParameter> parameters;  // "GROUP:NAME"
  std::vector<std::vector<int>> camera_mask;       // [frame][marker], bits 0–6
};

MarkerTrajectories ReadC3d(const std::filesystem::path& path, const TrajectoryReadOptions& options = {},
                           C3dInfo* info = nullptr);
MarkerTrajectories ParseC3d(const std::string& bytes, const std::string& source,
                            const TrajectoryReadOptions& options = {}, C3dInfo* info = nullptr);
// The C3D bytes of `trajectories` (Intel processor type; the first frame number is
// round(time_s[0] · rate) + 1, so times survive a round trip when they sit on the rate's grid).
std::string EncodeC3d(const MarkerTrajectories& trajectories, const C3dWriteOptions& options = {});
void WriteC3d(const MarkerTrajectories& trajectories, const std::filesystem::path& path,
              const C3dWriteOptions& options = {});

}  // namespace facecap
