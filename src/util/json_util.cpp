#include "util/json_util.h"

#include <cmath>

#include "util/error.h"

namespace facecap {

Json ParseJson(const std::string& text, const std::string& source) {
  try {
    return Json::parse(text);
  } catch (const Json::exception& e) {  // parse_error, and out_of_range for a number like 1E555
    std::string what = e.what();
    // Drop nlohmann's "[json.exception.parse_error.101] " prefix: the rest says where and why.
    if (const auto pos = what.find("] "); pos != std::string::npos) what = what.substr(pos + 2);
    throw InputError(source + ": invalid JSON: " + what);
  }
}

void CheckFormat(const Json& doc, const std::string& format, int max_version, const std::string& source) {
  if (!doc.is_object()) throw InputError(source + ": expected a JSON object");
  if (!doc.contains("format") || !doc["format"].is_string() || doc["format"] != format) {
    throw InputError(source + ": not a " + format + " file (its \"format\" field must be \"" + format + "\")");
  }
  if (!doc.contains("version") || !doc["version"].is_number_integer()) {
    throw InputError(source + ": \"version\" missing or not an integer");
  }
  const int version = doc["version"].get<int>();
  if (version < 1 || version > max_version) {
    throw InputError(source + ": " + format + " version " + std::to_string(version) +
                     " is not supported (this facecap reads up to version " + std::to_string(max_version) + ")");
  }
}

bool HasField(const Json& obj, const char* key) { return obj.is_object() && obj.contains(key); }

const Json& Field(const Json& obj, const char* key, const std::string& where) {
  if (!obj.is_object()) throw InputError(where + ": expected an object");
  const auto it = obj.find(key);
  if (it == obj.end()) throw InputError(where + ": missing field \"" + key + "\"");
  return *it;
}

double GetNumber(const Json& obj, const char* key, const std::string& where) {
  const Json& v = Field(obj, key, where);
  if (!v.is_number()) throw InputError(where + "." + key + ": expected a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) throw InputError(where + "." + key + ": not a finite number");
  return d;
}

double GetNumberOr(const Json& obj, const char* key, double fallback, const std::string& where) {
  return HasField(obj, key) ? GetNumber(obj, key, where) : fallback;
}

int GetInt(const Json& obj, const char* key, const std::string& where) {
  const Json& v = Field(obj, key, where);
  if (!v.is_number_integer()) throw InputError(where + "." + key + ": expected an integer");
  const auto i = v.get<long long>();
  if (i < -2147483647LL || i > 2147483647LL) throw InputError(where + "." + key + ": out of range");
  return static_cast<int>(i);
}

std::string GetString(const Json& obj, const char* key, const std::string& where) {
  const Json& v = Field(obj, key, where);
  if (!v.is_string()) throw InputError(where + "." + key + ": expected a string");
  return v.get<std::string>();
}

std::string GetStringOr(const Json& obj, const char* key, const std::string& fallback, const std::string& where) {
  return HasField(obj, key) ? GetString(obj, key, where) : fallback;
}

Eigen::Vector3d ToVec3(const Json& v, const std::string& where) {
  if (!v.is_array() || v.size() != 3) throw InputError(where + ": expected [x, y, z]");
  Eigen::Vector3d out;
  for (int k = 0; k < 3; ++k) {
    if (!v[k].is_number()) throw InputError(where + ": expected [x, y, z] of numbers");
    out[k] = v[k].get<double>();
  }
  if (!out.allFinite()) throw InputError(where + ": not finite");
  return out;
}

Eigen::Vector3d GetVec3(const Json& obj, const char* key, const std::string& where) {
  return ToVec3(Field(obj, key, where), where + "." + key);
}

Json FromVec3(const Eigen::Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); }

}  // namespace facecap
