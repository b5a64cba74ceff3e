// Point lists as CSV: three columns x,y,z per row, an optional header line (a first line whose
// fields are not all numbers), optional leading name column for named points.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

namespace facecap {

struct NamedPoints {
  std::vector<std::string> names;  // empty strings where the file has no name column
  Eigen::Matrix3Xd points;
};

// Reads x,y,z rows (or name,x,y,z when `allow_names`); throws InputError "<file>:<line>: …" for
// a wrong column count, a bad number, NaN/Inf, or an empty file.
NamedPoints ReadPointsCsv(const std::filesystem::path& path, bool allow_names = false);
NamedPoints ParsePointsCsv(const std::string& text, const std::string& source, bool allow_names);
void WritePointsCsv(const Eigen::Matrix3Xd& points, const std::filesystem::path& path,
                    const std::vector<std::string>& header = {"x", "y", "z"});

}  // namespace facecap
