#include "interchange/marker_trajectories.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <set>

#include "interchange/c3d.h"
#include "interchange/trc.h"
#include "interchange/wide_csv.h"
#include "util/error.h"

namespace facecap {

int MarkerTrajectories::Index(const std::string& name) const {
  const auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? -1 : static_cast<int>(it - names.begin());
}

void MarkerTrajectories::AddFrame(double time, const Eigen::Matrix3Xd& positions,
                                  const std::vector<bool>& valid_flags) {
  Eigen::Matrix3Xd p = positions;
  for (Eigen::Index j = 0; j < p.cols(); ++j) {
    if (static_cast<size_t>(j) >= valid_flags.size() || !valid_flags[j]) p.col(j).setConstant(std::nan(""));
  }
  time_s.push_back(time);
  positions_mm.push_back(std::move(p));
  valid.push_back(valid_flags);
}

void MarkerTrajectories::Validate(const std::string& source) const {
  if (names.empty()) throw InputError(source + ": no markers");
  std::set<std::string> seen;
  for (const std::string& n : names) {
    if (n.empty()) throw InputError(source + ": a marker has an empty name");
    if (!seen.insert(n).second) throw InputError(source + ": marker name '" + n + "' appears twice");
  }
  if (!(rate_hz > 0.0) || !std::isfinite(rate_hz)) {
    throw InputError(source + ": the frame rate must be > 0 (give one with --fps)");
  }
  const size_t f = time_s.size();
  if (positions_mm.size() != f || valid.size() != f || (!residual_mm.empty() && residual_mm.size() != f)) {
    throw InputError(source + ": per-frame arrays disagree in length");
  }
  const int n = markers();
  for (size_t i = 0; i < f; ++i) {
    if (!std::isfinite(time_s[i]) || (i > 0 && !(time_s[i] > time_s[i - 1]))) {
      throw InputError(source + ": frame " + std::to_string(i) + ": times must increase strictly");
    }
    if (positions_mm[i].cols() != n || static_cast<int>(valid[i].size()) != n ||
        (!residual_mm.empty() && residual_mm[i].size() != n)) {
      throw InputError(source + ": frame " + std::to_string(i) + " does not have " + std::to_string(n) + " markers");
    }
    for (int j = 0; j < n; ++j) {
      if (valid[i][j] && !positions_mm[i].col(j).allFinite()) {
        throw InputError(source + ": frame " + std::to_string(i) + ", marker '" + names[j] +
                         "': a valid sample has a non-finite coordinate");
      }
    }
  }
}

double MmPerUnit(const std::string& units, const std::string& source) {
  std::string u;
  for (char c : units) {
    if (!std::isspace(static_cast<unsigned char>(c)) && c != '\0')
      u += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  if (u == "mm") return 1.0;
  if (u == "cm") return 10.0;
  if (u == "m") return 1000.0;
  throw InputError(source + ": units '" + units + "' are not mm, cm or m (give the right ones with --units)");
}

namespace {

std::string Extension(const std::filesystem::path& path) {
  std::string e = path.extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

}  // namespace

MarkerTrajectories ReadTrajectories(const std::filesystem::path& path, const TrajectoryReadOptions& options) {
  const std::string e = Extension(path);
  if (e == ".c3d") return ReadC3d(path, options);
  if (e == ".trc") return ReadTrc(path, options);
  if (e == ".csv") return ReadWideCsv(path, options);
  throw InputError(path.string() + ": unknown trajectory format '" + e + "' (expected .c3d, .trc or .csv)");
}

void WriteTrajectories(const MarkerTrajectories& trajectories, const std::filesystem::path& path) {
  const std::string e = Extension(path);
  if (e == ".c3d") return WriteC3d(trajectories, path);
  if (e == ".trc") return WriteTrc(trajectories, path);
  if (e == ".csv") return WriteWideCsv(trajectories, path);
  throw InputError(path.string() + ": unknown trajectory format '" + e + "' (expected .c3d, .trc or .csv)");
}

}  // namespace facecap
