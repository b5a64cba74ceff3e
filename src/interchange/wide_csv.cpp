#include "interchange/wide_csv.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "interchange/text_table.h"
#include "util/error.h"
#include "util/file_util.h"

namespace facecap {

using namespace interchange_detail;

MarkerTrajectories ParseWideCsv(const std::string& text, const std::string& source,
                                const TrajectoryReadOptions& options) {
  const std::vector<std::string> lines = SplitLines(text);
  std::size_t first = 0;
  while (first < lines.size() && IsBlank(lines[first])) ++first;
  if (first == lines.size())
    throw InputError(source + ": empty file (expected a header `time,NAME_x,NAME_y,NAME_z,…`)");
  const std::vector<std::string> header = SplitFields(lines[first], ',');
  int time_col = -1;
  struct Columns {
    int c[3] = {-1, -1, -1};
    int lost = -1;
  };
  std::vector<std::string> order;
  std::map<std::string, Columns> cols;
  for (std::size_t i = 0; i < header.size(); ++i) {
    const std::string h = Trim(header[i]);
    const int col = static_cast<int>(i);
    if (h == "time" || h == "time_s") {
      if (time_col >= 0) throw InputError(source + ":" + std::to_string(first + 1) + ": two time columns");
      time_col = col;
      continue;
    }
    if (h == "frame" && i == 0) continue;
    const std::size_t us = h.rfind('_');
    const std::string suffix = us == std::string::npos ? "" : h.substr(us + 1);
    const std::string name = us == std::string::npos ? "" : h.substr(0, us);
    if (name.empty() || (suffix != "x" && suffix != "y" && suffix != "z" && suffix != "lost")) {
      throw InputError(source + ":" + std::to_string(first + 1) + ": column " + std::to_string(i + 1) + " '" + h +
                       "' is not time, frame or NAME_x / NAME_y / NAME_z / NAME_lost");
    }
    if (!cols.count(name)) order.push_back(name);
    Columns& c = cols[name];
    int* slot = suffix == "lost" ? &c.lost : &c.c[suffix[0] - 'x'];
    if (*slot >= 0) throw InputError(source + ":" + std::to_string(first + 1) + ": column '" + h + "' appears twice");
    *slot = col;
  }
  if (time_col < 0)
    throw InputError(source + ":" + std::to_string(first + 1) + ": no time column (expected `time` or `time_s`)");
  if (order.empty()) throw InputError(source + ": no marker columns (expected NAME_x, NAME_y, NAME_z)");
  for (const std::string& name : order) {
    for (int k = 0; k < 3; ++k) {
      if (cols[name].c[k] < 0) {
        throw InputError(source + ": marker '" + name + "' has no " + name + "_" + static_cast<char>('x' + k) +
                         " column");
      }
    }
  }
  double mm = 1.0;
  MarkerTrajectories t;
  t.source_units = "mm";
  if (!options.units.empty()) {
    mm = MmPerUnit(options.units, source);
    t.source_units = options.units;
  }
  t.names = order;
  const int n = static_cast<int>(order.size());
  Eigen::Matrix3Xd pos(3, n);
  std::vector<bool> valid(static_cast<std::size_t>(n));
  for (std::size_t li = first + 1; li < lines.size(); ++li) {
    const int line = static_cast<int>(li) + 1;
    if (IsBlank(lines[li])) continue;
    const std::vector<std::string> f = SplitFields(lines[li], ',');
    if (f.size() != header.size()) {
      throw InputError(source + ":" + std::to_string(line) + ": " + std::to_string(f.size()) +
                       " fields, the header has " + std::to_string(header.size()));
    }
    const double time = ParseNumber(f[static_cast<std::size_t>(time_col)], source, line, "time");
    if (!t.time_s.empty() && !(time > t.time_s.back())) {
      throw InputError(source + ":" + std::to_string(line) + ": time " + Trim(f[static_cast<std::size_t>(time_col)]) +
                       " does not come after the previous row's");
    }
    for (int j = 0; j < n; ++j) {
      const Columns& c = cols[order[j]];
      double xyz[3];
      bool ok = true;
      if (c.lost >= 0) {
        double lost = 0.0;
        if (ParseSample(f[static_cast<std::size_t>(c.lost)], source, line, c.lost + 1, &lost) && lost != 0.0)
          ok = false;
      }
      // A sample flagged lost is not read: its numbers are whatever the tracker last predicted.
      for (int k = 0; k < 3 && ok; ++k)
        ok = ParseSample(f[static_cast<std::size_t>(c.c[k])], source, line, c.c[k] + 1, &xyz[k]);
      valid[j] = ok;
      pos.col(j) =
          ok ? Eigen::Vector3d(Eigen::Vector3d(xyz[0], xyz[1], xyz[2]) * mm) : Eigen::Vector3d::Constant(std::nan(""));
    }
    t.AddFrame(time, pos, valid);
  }
  if (options.rate_hz > 0.0) {
    t.rate_hz = options.rate_hz;
  } else if (t.frames() >= 2) {
    std::vector<double> dt;
    for (int i = 1; i < t.frames(); ++i) dt.push_back(t.time_s[i] - t.time_s[i - 1]);
    std::nth_element(dt.begin(), dt.begin() + static_cast<long>(dt.size() / 2), dt.end());
    t.rate_hz = 1.0 / dt[dt.size() / 2];
    // Times printed with a few decimals (1/30 s as 0.033333) measure 30.0003 Hz: take the whole
    // rate they were rounded from.
    const double whole = std::round(t.rate_hz);
    if (whole > 0.0 && std::abs(t.rate_hz - whole) < 1e-4 * whole) t.rate_hz = whole;
  } else {
    throw InputError(source + ": " + std::to_string(t.frames()) +
                     " data rows: the frame rate cannot be measured; give it with --fps");
  }
  t.Validate(source);
  return t;
}

MarkerTrajectories ReadWideCsv(const std::filesystem::path& path, const TrajectoryReadOptions& options) {
  return ParseWideCsv(ReadTextFile(path), path.string(), options);
}

std::string EncodeWideCsv(const MarkerTrajectories& t) {
  t.Validate("CSV writer");
  for (const std::string& name : t.names) {
    if (name.find_first_of(",\"\r\n") != std::string::npos) {
      throw InputError("CSV writer: marker name '" + name + "' holds a comma, a quote or a line break");
    }
  }
  std::string out = "time";
  for (const std::string& name : t.names) out += "," + name + "_x," + name + "_y," + name + "_z";
  out += "\n";
  for (int f = 0; f < t.frames(); ++f) {
    out += FormatNumber(t.time_s[f]);
    AppendSamples(t, f, ',', &out);
  }
  return out;
}

void WriteWideCsv(const MarkerTrajectories& t, const std::filesystem::path& path) {
  WriteFileAtomic(path, EncodeWideCsv(t));
}

}  // namespace facecap
