#include "interchange/text_table.h"

#include <charconv>
#include <cmath>
#include <cstdio>

#include "util/error.h"

namespace facecap::interchange_detail {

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

std::string TrimSpaces(const std::string& s) {
  std::size_t a = 0, b = s.size();
  while (a < b && (s[a] == ' ' || s[a] == '\t' || s[a] == '\r')) ++a;
  while (b > a && (s[b - 1] == ' ' || s[b - 1] == '\t' || s[b - 1] == '\r')) --b;
  return s.substr(a, b - a);
}

bool IsBlank(const std::string& s) { return TrimSpaces(s).empty(); }

namespace {

bool ToDouble(const std::string& t, double* v) {
  if (t.empty()) return false;
  const char* first = t.data();
  if (*first == '+') ++first;
  const auto [ptr, ec] = std::from_chars(first, t.data() + t.size(), *v);
  return ec == std::errc() && ptr == t.data() + t.size();
}

}  // namespace

bool ParseSample(const std::string& field, const std::string& source, int line, int column, double* value) {
  const std::string t = TrimSpaces(field);
  if (t.empty()) return false;
  double v = 0.0;
  if (!ToDouble(t, &v)) {
    throw InputError(source + ":" + std::to_string(line) + ": column " + std::to_string(column) + ": '" +
                     t.substr(0, 40) + "' is not a number");
  }
  if (std::isnan(v)) return false;
  if (!std::isfinite(v)) {
    throw InputError(source + ":" + std::to_string(line) + ": column " + std::to_string(column) + ": '" + t +
                     "' is not a finite number");
  }
  *value = v;
  return true;
}

double ParseNumber(const std::string& field, const std::string& source, int line, const std::string& what) {
  const std::string t = TrimSpaces(field);
  double v = 0.0;
  if (!ToDouble(t, &v) || !std::isfinite(v)) {
    throw InputError(source + ":" + std::to_string(line) + ": " + what + " '" + t.substr(0, 40) + "' is not a number");
  }
  return v;
}

std::string FormatNumber(double v) {
  char buf[64];
  const auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return ec == std::errc() ? std::string(buf, ptr) : std::string("nan");
}

void AppendSamples(const MarkerTrajectories& t, int f, char delimiter, std::string* out) {
  for (int j = 0; j < t.markers(); ++j) {
    for (int c = 0; c < 3; ++c) {
      *out += delimiter;
      if (t.valid[f][j]) *out += FormatNumber(t.positions_mm[f](c, j));
    }
  }
  *out += '\n';
}

}  // namespace facecap::interchange_detail
