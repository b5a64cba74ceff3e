#include "interchange/trc.h"

#include <cmath>
#include <map>

#include "interchange/text_table.h"
#include "util/error.h"
#include "util/file_util.h"

namespace facecap {

using namespace interchange_detail;

MarkerTrajectories ParseTrc(const std::string& text, const std::string& source, const TrajectoryReadOptions& options) {
  const std::vector<std::string> lines = SplitLines(text);
  if (lines.empty() || Trim(lines[0]).rfind("PathFileType", 0) != 0) {
    throw InputError(source + ": not a TRC file (the first line must start with PathFileType)");
  }
  if (lines.size() < 5) {
    throw InputError(source + ": truncated: a TRC file has 5 header lines, this one has " +
                     std::to_string(lines.size()));
  }
  const std::vector<std::string> keys = SplitFields(lines[1], '\t');
  const std::vector<std::string> values = SplitFields(lines[2], '\t');
  std::map<std::string, std::string> header;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const std::string k = Trim(keys[i]);
    if (!k.empty()) header[k] = i < values.size() ? Trim(values[i]) : std::string();
  }
  auto need = [&](const char* key) -> const std::string& {
    const auto it = header.find(key);
    if (it == header.end() || it->second.empty()) {
      throw InputError(source + ":2: the header has no " + std::string(key) +
                       " (line 2 names the fields, line 3 their values)");
    }
    return it->second;
  };
  double rate = ParseNumber(need("DataRate"), source, 3, "DataRate");
  const double frames_d = ParseNumber(need("NumFrames"), source, 3, "NumFrames");
  const double markers_d = ParseNumber(need("NumMarkers"), source, 3, "NumMarkers");
  if (frames_d < 0 || frames_d != std::floor(frames_d) || frames_d > 1e8) {
    throw InputError(source + ":3: NumFrames " + need("NumFrames") + " is not a frame count");
  }
  if (markers_d < 1 || markers_d != std::floor(markers_d) || markers_d > 1e5) {
    throw InputError(source + ":3: NumMarkers " + need("NumMarkers") + " is not a marker count ≥ 1");
  }
  const int num_frames = static_cast<int>(frames_d), n = static_cast<int>(markers_d);
  std::string units = header.count("Units") && !header["Units"].empty() ? header["Units"] : "mm";
  if (!options.units.empty()) units = options.units;
  const double mm = MmPerUnit(units, source + ":3: Units");
  if (options.rate_hz > 0.0) rate = options.rate_hz;
  if (!(rate > 0.0)) throw InputError(source + ":3: DataRate must be > 0 (or give --fps)");

  const std::vector<std::string> name_fields = SplitFields(lines[3], '\t');
  MarkerTrajectories t;
  t.rate_hz = rate;
  t.source_units = units;
  for (int j = 0; j < n; ++j) {
    const std::size_t c = 2 + 3 * static_cast<std::size_t>(j);
    const std::string name = c < name_fields.size() ? Trim(name_fields[c]) : std::string();
    if (name.empty()) {
      throw InputError(source + ":4: NumMarkers is " + std::to_string(n) +
                       " but the marker-name line has no name for marker " + std::to_string(j + 1) + " (column " +
                       std::to_string(c + 1) + ")");
    }
    t.names.push_back(name);
  }
  const std::size_t width = 2 + 3 * static_cast<std::size_t>(n);
  Eigen::Matrix3Xd pos(3, n);
  std::vector<bool> valid(static_cast<std::size_t>(n));
  for (std::size_t li = 5; li < lines.size(); ++li) {
    const int line = static_cast<int>(li) + 1;
    if (IsBlank(lines[li])) continue;
    std::vector<std::string> f = SplitFields(lines[li], '\t');
    while (f.size() > width && IsBlank(f.back())) f.pop_back();
    if (f.size() > width) {
      throw InputError(source + ":" + std::to_string(line) + ": " + std::to_string(f.size()) + " fields, but " +
                       std::to_string(n) + " markers make " + std::to_string(width) + " (Frame#, Time, X Y Z each)");
    }
    if (f.size() < 2) throw InputError(source + ":" + std::to_string(line) + ": a data row needs Frame# and Time");
    const double time = ParseNumber(f[1], source, line, "Time");
    f.resize(width);
    for (int j = 0; j < n; ++j) {
      double xyz[3];
      bool ok = true;
      for (int c = 0; c < 3; ++c) {
        const int col = 2 + 3 * j + c;
        ok = ParseSample(f[static_cast<std::size_t>(col)], source, line, col + 1, &xyz[c]) && ok;
      }
      valid[j] = ok;
      pos.col(j) =
          ok ? Eigen::Vector3d(Eigen::Vector3d(xyz[0], xyz[1], xyz[2]) * mm) : Eigen::Vector3d::Constant(std::nan(""));
    }
    if (!t.time_s.empty() && !(time > t.time_s.back())) {
      throw InputError(source + ":" + std::to_string(line) + ": Time " + f[1] +
                       " does not come after the previous row's");
    }
    t.AddFrame(time, pos, valid);
  }
  if (t.frames() != num_frames) {
    throw InputError(source + ": NumFrames says " + std::to_string(num_frames) + " but the file has " +
                     std::to_string(t.frames()) + " data rows" + (t.frames() < num_frames ? " (truncated?)" : ""));
  }
  t.Validate(source);
  return t;
}

MarkerTrajectories ReadTrc(const std::filesystem::path& path, const TrajectoryReadOptions& options) {
  return ParseTrc(ReadTextFile(path), path.string(), options);
}

std::string EncodeTrc(const MarkerTrajectories& t, const std::string& file_name) {
  t.Validate("TRC writer");
  for (const std::string& name : t.names) {
    if (name.find_first_of("\t\r\n") != std::string::npos) {
      throw InputError("TRC writer: marker name '" + name + "' holds a tab or a line break");
    }
  }
  const int n = t.markers();
  const std::string rate = FormatNumber(t.rate_hz);
  std::string out = "PathFileType\t4\t(X/Y/Z)\t" + file_name + "\n";
  out += "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n";
  out += rate + "\t" + rate + "\t" + std::to_string(t.frames()) + "\t" + std::to_string(n) + "\tmm\t" + rate + "\t1\t" +
         std::to_string(t.frames()) + "\n";
  out += "Frame#\tTime";
  for (const std::string& name : t.names) out += "\t" + name + "\t\t";
  out += "\n\t";
  for (int j = 1; j <= n; ++j) {
    const std::string k = std::to_string(j);
    out += "\tX" + k + "\tY" + k + "\tZ" + k;
  }
  out += "\n\n";
  for (int f = 0; f < t.frames(); ++f) {
    out += std::to_string(f + 1) + "\t" + FormatNumber(t.time_s[f]);
    AppendSamples(t, f, '\t', &out);
  }
  return out;
}

void WriteTrc(const MarkerTrajectories& t, const std::filesystem::path& path) {
  WriteFileAtomic(path, EncodeTrc(t, path.filename().string()));
}

}  // namespace facecap
