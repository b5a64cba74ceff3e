// Helpers for reading versioned JSON documents with messages that name the file and field.
// nlohmann-json does the parsing; these only check shapes and ranges.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>

namespace facecap {

using Json = nlohmann::json;

// Parses `text`; a syntax error becomes InputError "<source>: invalid JSON: <line/column…>".
Json ParseJson(const std::string& text, const std::string& source);

// Checks "format" and "version" (refusing a newer version than `max_version`).
void CheckFormat(const Json& doc, const std::string& format, int max_version, const std::string& source);

// Field access: `where` is the path of the enclosing object for messages ("muscles[2]").
const Json& Field(const Json& obj, const char* key, const std::string& where);
bool HasField(const Json& obj, const char* key);
double GetNumber(const Json& obj, const char* key, const std::string& where);
double GetNumberOr(const Json& obj, const char* key, double fallback, const std::string& where);
int GetInt(const Json& obj, const char* key, const std::string& where);
std::string GetString(const Json& obj, const char* key, const std::string& where);
std::string GetStringOr(const Json& obj, const char* key, const std::string& fallback, const std::string& where);
Eigen::Vector3d GetVec3(const Json& obj, const char* key, const std::string& where);
Eigen::Vector3d ToVec3(const Json& value, const std::string& where);
Json FromVec3(const Eigen::Vector3d& v);

}  // namespace facecap
