#include "util/csv.h"

#include <charconv>
#include <cmath>
#include <sstream>
#include <string_view>

#include "util/error.h"
#include "util/file_util.h"

namespace facecap {

std::vector<std::string> SplitLines(const std::string& text) {
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(std::move(line));
    start = end + 1;
  }
  return lines;
}

std::vector<std::string> SplitFields(const std::string& line, char delimiter) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t end = line.find(delimiter, start);
    out.push_back(line.substr(start, end == std::string::npos ? std::string::npos : end - start));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return out;
}

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

namespace {

// The digits of a trimmed number: without its one leading '+' (which std::from_chars refuses),
// or empty when there is nothing after it or another sign follows it.
std::string_view Digits(const std::string& t) {
  std::string_view d = t;
  if (!d.empty() && d.front() == '+') {
    d.remove_prefix(1);
    if (d.empty() || d.front() == '+' || d.front() == '-') return {};
  }
  return d;
}

}  // namespace

NumberText ReadDouble(const std::string& text, double* out) {
  const std::string t = Trim(text);
  const std::string_view d = Digits(t);
  if (d.empty()) return NumberText::kNotANumber;
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(d.data(), d.data() + d.size(), value);
  if (ec == std::errc::result_out_of_range) return NumberText::kOutOfRange;
  if (ec != std::errc() || ptr != d.data() + d.size()) return NumberText::kNotANumber;
  *out = value;
  return std::isfinite(value) ? NumberText::kNumber : NumberText::kNotFinite;
}

bool ParseDouble(const std::string& text, double* out) {
  const NumberText r = ReadDouble(text, out);
  return r == NumberText::kNumber || r == NumberText::kNotFinite;
}

bool ParseInt(const std::string& text, int* out) {
  const std::string t = Trim(text);
  const std::string_view d = Digits(t);
  if (d.empty()) return false;
  int value = 0;
  const auto [ptr, ec] = std::from_chars(d.data(), d.data() + d.size(), value);
  if (ec != std::errc() || ptr != d.data() + d.size()) return false;
  *out = value;
  return true;
}

namespace {

// A comma-separated line's fields, each trimmed.
std::vector<std::string> TrimmedFields(const std::string& line) {
  std::vector<std::string> fields = SplitFields(line, ',');
  for (std::string& f : fields) f = Trim(f);
  return fields;
}

}  // namespace

NamedPoints ParsePointsCsv(const std::string& text, const std::string& source, bool allow_names) {
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  std::vector<std::string> names;
  std::vector<Eigen::Vector3d> points;
  bool first = true;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string trimmed = Trim(line);
    if (trimmed.empty() || trimmed[0] == '#') continue;
    const std::vector<std::string> f = TrimmedFields(trimmed);
    const bool named = allow_names && f.size() == 4;
    const size_t offset = named ? 1 : 0;
    double v[3];
    bool numeric = f.size() == 3 + offset;
    for (size_t k = 0; numeric && k < 3; ++k) numeric = ParseDouble(f[offset + k], &v[k]);
    if (!numeric) {
      if (first) {  // a header line
        first = false;
        continue;
      }
      const std::string where = source + ":" + std::to_string(line_no) + ": ";
      if (f.size() != 3 + offset) {
        throw InputError(where + "expected " + std::string(allow_names ? "x,y,z or name,x,y,z" : "x,y,z") +
                         " (3 numbers), found " + std::to_string(f.size()) + " fields");
      }
      throw InputError(where + "not a number in \"" + trimmed + "\"");
    }
    first = false;
    if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2])) {
      throw InputError(source + ":" + std::to_string(line_no) + ": NaN/Inf not allowed");
    }
    names.push_back(named ? f[0] : "");
    points.emplace_back(v[0], v[1], v[2]);
  }
  if (points.empty()) throw InputError(source + ": no points (expected rows of x,y,z)");
  NamedPoints out;
  out.names = names;
  out.points.resize(3, static_cast<Eigen::Index>(points.size()));
  for (size_t i = 0; i < points.size(); ++i) out.points.col(static_cast<Eigen::Index>(i)) = points[i];
  return out;
}

NamedPoints ReadPointsCsv(const std::filesystem::path& path, bool allow_names) {
  return ParsePointsCsv(ReadTextFile(path), path.string(), allow_names);
}

int CsvTable::Column(const std::string& name) const {
  for (size_t c = 0; c < columns.size(); ++c) {
    if (columns[c] == name) return static_cast<int>(c);
  }
  return -1;
}

int CsvTable::RequireColumn(const std::string& name) const {
  const int c = Column(name);
  if (c < 0) throw InputError(source + ": no '" + name + "' column in the header");
  return c;
}

double CsvTable::Number(std::size_t row, int column) const {
  const std::string& field = rows.at(row).at(static_cast<size_t>(column));
  double v = 0.0;
  if (!ParseDouble(field, &v) || !std::isfinite(v)) {
    throw InputError(source + ":" + std::to_string(lines[row]) + ": column '" + columns[static_cast<size_t>(column)] +
                     "': '" + field + "' is not a finite number");
  }
  return v;
}

CsvTable ParseCsvTable(const std::string& text, const std::string& source) {
  CsvTable table;
  table.source = source;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  bool have_header = false;
  while (std::getline(in, line)) {
    ++line_no;
    if (Trim(line).empty()) continue;
    std::vector<std::string> f = TrimmedFields(line);
    if (!have_header) {
      table.columns = std::move(f);
      have_header = true;
      continue;
    }
    if (f.size() != table.columns.size()) {
      throw InputError(source + ":" + std::to_string(line_no) + ": expected " + std::to_string(table.columns.size()) +
                       " fields (as the header), found " + std::to_string(f.size()));
    }
    table.rows.push_back(std::move(f));
    table.lines.push_back(line_no);
  }
  if (!have_header) throw InputError(source + ": empty file; expected a header line of column names");
  return table;
}

CsvTable ReadCsvTable(const std::filesystem::path& path) { return ParseCsvTable(ReadTextFile(path), path.string()); }

PoseTable ReadPoseTable(const std::filesystem::path& path) {
  const CsvTable t = ReadCsvTable(path);
  const int c_frame = t.RequireColumn("frame"), c_time = t.RequireColumn("time_s");
  std::vector<int> cols;
  for (const char* n : {"r00", "r01", "r02", "r10", "r11", "r12", "r20", "r21", "r22", "tx", "ty", "tz"}) {
    cols.push_back(t.RequireColumn(n));
  }
  PoseTable out;
  for (size_t r = 0; r < t.rows.size(); ++r) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    for (int k = 0; k < 9; ++k) pose.linear()(k / 3, k % 3) = t.Number(r, cols[static_cast<size_t>(k)]);
    for (int k = 0; k < 3; ++k) pose.translation()[k] = t.Number(r, cols[9 + static_cast<size_t>(k)]);
    const Eigen::Matrix3d& rot = pose.linear();
    if (!(rot * rot.transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-6) || rot.determinant() < 0.0) {
      throw InputError(t.source + ":" + std::to_string(t.lines[r]) + ": r00…r22 are not a rotation");
    }
    out.frames.push_back(std::lround(t.Number(r, c_frame)));
    out.times.push_back(t.Number(r, c_time));
    out.poses.push_back(pose);
  }
  return out;
}

void WritePointsCsv(const Eigen::Matrix3Xd& points, const std::filesystem::path& path,
                    const std::vector<std::string>& header) {
  std::ostringstream out;
  out.precision(17);
  for (size_t i = 0; i < header.size(); ++i) out << (i ? "," : "") << header[i];
  if (!header.empty()) out << "\n";
  for (Eigen::Index j = 0; j < points.cols(); ++j) {
    out << points(0, j) << "," << points(1, j) << "," << points(2, j) << "\n";
  }
  WriteFileAtomic(path, out.str());
}

}  // namespace facecap
