#include "interchange/text_table.h"

#include <charconv>
#include <cmath>
#include <cstdio>

#include "util/error.h"

namespace facecap::interchange_detail {

bool IsBlank(const std::string& s) { return Trim(s).empty(); }

bool ParseSample(const std::string& field, const std::string& source, int line, int column, double* value) {
  const std::string t = Trim(field);
  if (t.empty()) return false;
  double v = 0.0;
  if (!ParseDouble(t, &v)) {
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
  const std::string t = Trim(field);
  double v = 0.0;
  if (!ParseDouble(t, &v) || !std::isfinite(v)) {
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
