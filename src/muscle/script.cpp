#include "muscle/script.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <istream>
#include <sstream>
#include <system_error>
#include <unordered_map>
#include <unordered_set>

#include "util/csv.h"
#include "util/error.h"
#include "util/file_util.h"

namespace facecap {

namespace {

constexpr int kFormatVersion = 1;
constexpr std::string_view kMagic = "facecap-script";

// Shortest text that reads back to exactly `x` (std::to_chars round-trip guarantee).
std::string FormatDouble(double x) {
  char buffer[64];
  const std::to_chars_result result = std::to_chars(buffer, buffer + sizeof(buffer), x);
  return std::string(buffer, result.ptr);
}

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

// A name is written as one whitespace-separated token, so it must not contain whitespace or the
// comment character.
bool IsValidName(std::string_view name) {
  return !name.empty() &&
         std::none_of(name.begin(), name.end(), [](char c) { return IsSpace(c) || c == '\n' || c == '#'; });
}

// Splits a line into whitespace-separated tokens after dropping any `#` comment; '\r' counts as
// whitespace, so CRLF files read like LF ones.
std::vector<std::string_view> Tokenize(std::string_view line) {
  if (const size_t hash = line.find('#'); hash != std::string_view::npos) {
    line = line.substr(0, hash);
  }
  std::vector<std::string_view> tokens;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && IsSpace(line[i])) ++i;
    const size_t start = i;
    while (i < line.size() && !IsSpace(line[i])) ++i;
    if (i > start) tokens.push_back(line.substr(start, i - start));
  }
  return tokens;
}

bool StartsWithNoCase(std::string_view s, std::string_view prefix) {
  if (s.size() < prefix.size()) return false;
  for (size_t i = 0; i < prefix.size(); ++i) {
    const char c = (s[i] >= 'A' && s[i] <= 'Z') ? static_cast<char>(s[i] - 'A' + 'a') : s[i];
    if (c != prefix[i]) return false;
  }
  return true;
}

// Whether a line's first token is meant as a number (so the line is a keyframe row), as opposed
// to a header key.
bool LooksNumeric(std::string_view token) {
  const char c = token.front();
  if ((c >= '0' && c <= '9') || c == '.' || c == '+' || c == '-') return true;
  return StartsWithNoCase(token, "nan") || StartsWithNoCase(token, "inf");
}

std::string Quote(std::string_view s) { return "'" + std::string(s) + "'"; }

std::string JoinNames(const std::vector<std::string>& names) {
  std::string out;
  for (size_t i = 0; i < names.size(); ++i) {
    if (i > 0) out += ", ";
    out += names[i];
  }
  return out;
}

std::string SourcePrefix(const Script& script) {
  return script.source_name.empty() ? std::string("script") : script.source_name;
}

// Reads one script line by line; every failure names the source and the current line.
class ScriptParser {
 public:
  ScriptParser(std::istream& in, const std::string& source_name) : in_(in), source_name_(source_name) {}

  Script Parse() {
    script_.source_name = source_name_;
    std::string line;
    while (std::getline(in_, line)) {
      ++line_;
      const std::vector<std::string_view> tokens = Tokenize(line);
      if (tokens.empty()) continue;
      if (!seen_version_) {
        ParseVersion(tokens);
      } else if (LooksNumeric(tokens.front())) {
        ParseRow(tokens);
      } else {
        ParseHeader(tokens);
      }
    }
    if (in_.bad()) Fail("read error");
    if (!seen_version_) {
      line_ = std::max(line_, 1);
      Fail("empty script; not a facecap script (expected 'facecap-script 1')");
    }
    if (script_.times.empty()) {
      RequireHeaders("at the end of the script");
      Fail("no keyframes (the script has a header but no rows)");
    }
    script_.Validate();
    return std::move(script_);
  }

 private:
  [[noreturn]] void Fail(const std::string& what) const {
    throw InputError(source_name_ + ":" + std::to_string(line_) + ": " + what);
  }

  // Parses a whole token as a finite double (util/csv.h ReadDouble); `what` names it in messages
  // ("the time", "fps"…).
  double ParseNumber(std::string_view token, const std::string& what) const {
    double value = 0.0;
    switch (ReadDouble(std::string(token), &value)) {
      case NumberText::kNumber:
        return value;
      case NumberText::kOutOfRange:
        Fail("number " + Quote(token) + " for " + what + " is out of range");
      case NumberText::kNotFinite:
        Fail("NaN/Inf not allowed (found " + Quote(token) + " for " + what + ")");
      case NumberText::kNotANumber:
        break;
    }
    Fail("bad number " + Quote(token) + " for " + what);
  }

  void ParseVersion(const std::vector<std::string_view>& tokens) {
    if (tokens.front() != kMagic) {
      Fail("not a facecap script (expected 'facecap-script 1')");
    }
    int version = 0;
    if (tokens.size() != 2 || !ParseInt(std::string(tokens[1]), &version)) {
      Fail("malformed version line (expected 'facecap-script 1')");
    }
    if (version > kFormatVersion) {
      Fail("script version " + std::to_string(version) + " is newer than this facecap supports (" +
           std::to_string(kFormatVersion) + ")");
    }
    if (version < kFormatVersion) {
      Fail("script version " + std::to_string(version) + " is not valid (expected " + std::to_string(kFormatVersion) +
           ")");
    }
    seen_version_ = true;
  }

  // Records that header `key` is given on this line; fails if it was given before.
  void MarkHeader(std::string_view key, int& key_line) const {
    if (first_row_line_ != 0) {
      Fail("header " + Quote(key) + " must come before the first keyframe row (line " +
           std::to_string(first_row_line_) + ")");
    }
    if (key_line != 0) {
      Fail("duplicate header " + Quote(key) + " (first given on line " + std::to_string(key_line) + ")");
    }
    key_line = line_;
  }

  void ParseHeader(const std::vector<std::string_view>& tokens) {
    const std::string_view key = tokens.front();
    const size_t arg_count = tokens.size() - 1;
    if (key == "fps") {
      MarkHeader(key, fps_line_);
      if (arg_count != 1) Fail("'fps' expects one value, found " + std::to_string(arg_count));
      const double fps = ParseNumber(tokens[1], "fps");
      if (!(fps > 0.0)) Fail("fps must be > 0, found " + std::string(tokens[1]));
      script_.fps = fps;
    } else if (key == "face") {
      MarkHeader(key, face_line_);
      if (arg_count != 1) Fail("'face' expects one name, found " + std::to_string(arg_count));
      script_.face = std::string(tokens[1]);
    } else if (key == "interpolation") {
      MarkHeader(key, interpolation_line_);
      if (arg_count != 1) {
        Fail("'interpolation' expects one of step, linear or cubic, found " + std::to_string(arg_count) + " words");
      }
      const std::optional<Interpolation> interpolation = ParseInterpolation(tokens[1]);
      if (!interpolation) {
        Fail("unknown interpolation " + Quote(tokens[1]) + " (expected step, linear or cubic)");
      }
      script_.interpolation = *interpolation;
    } else if (key == "dofs") {
      MarkHeader(key, dofs_line_);
      if (arg_count == 0) Fail("'dofs' lists no DOF names");
      std::unordered_set<std::string_view> seen;
      for (size_t i = 1; i < tokens.size(); ++i) {
        if (!seen.insert(tokens[i]).second) {
          Fail("duplicate DOF name " + Quote(tokens[i]) + " in 'dofs'");
        }
        script_.dof_names.emplace_back(tokens[i]);
      }
      script_.dofs_line = line_;
    } else if (first_row_line_ != 0) {
      // After the rows have started, a non-numeric first token is a broken row, not a header.
      Fail("bad number " + Quote(key) + " for the time");
    } else {
      Fail("unknown header key " + Quote(key) + " (expected fps, face, interpolation or dofs)");
    }
  }

  void RequireHeaders(const std::string& where) const {
    if (fps_line_ == 0) Fail("missing 'fps' header " + where);
    if (dofs_line_ == 0) Fail("missing 'dofs' header " + where);
  }

  void ParseRow(const std::vector<std::string_view>& tokens) {
    if (first_row_line_ == 0) {
      RequireHeaders("before the first keyframe row");
      first_row_line_ = line_;
    }
    const size_t dof_count = script_.dof_names.size();
    if (tokens.size() - 1 != dof_count) {
      Fail("expected " + std::to_string(dof_count) + " values after the time, found " +
           std::to_string(tokens.size() - 1));
    }
    const double t = ParseNumber(tokens[0], "the time");
    if (!script_.times.empty() && !(t > script_.times.back())) {
      Fail("time " + FormatDouble(t) + " is not after the previous row's " + FormatDouble(script_.times.back()) +
           " (times must strictly increase)");
    }
    Eigen::VectorXd v(static_cast<Eigen::Index>(dof_count));
    for (size_t i = 0; i < dof_count; ++i) {
      v[static_cast<Eigen::Index>(i)] =
          ParseNumber(tokens[i + 1], "value " + std::to_string(i + 1) + " (DOF " + Quote(script_.dof_names[i]) + ")");
    }
    script_.times.push_back(t);
    script_.values.push_back(std::move(v));
  }

  std::istream& in_;
  const std::string& source_name_;
  Script script_;
  int line_ = 0;
  bool seen_version_ = false;
  // 1-based line where each header was given; 0 while not yet seen.
  int fps_line_ = 0;
  int face_line_ = 0;
  int interpolation_line_ = 0;
  int dofs_line_ = 0;
  int first_row_line_ = 0;
};

}  // namespace

std::string_view InterpolationName(Interpolation interpolation) {
  switch (interpolation) {
    case Interpolation::kStep:
      return "step";
    case Interpolation::kLinear:
      return "linear";
    case Interpolation::kCubic:
      return "cubic";
  }
  return "unknown";
}

std::optional<Interpolation> ParseInterpolation(std::string_view name) {
  for (const Interpolation i : {Interpolation::kStep, Interpolation::kLinear, Interpolation::kCubic}) {
    if (name == InterpolationName(i)) return i;
  }
  return std::nullopt;
}

double Script::Duration() const { return times.size() < 2 ? 0.0 : times.back() - times.front(); }

Eigen::VectorXd Script::Sample(double t) const {
  if (times.empty() || values.size() != times.size()) {
    throw InputError(SourcePrefix(*this) + ": cannot sample a script with no keyframes");
  }
  if (std::isnan(t)) throw InputError(SourcePrefix(*this) + ": sample time is NaN");
  if (t <= times.front()) return values.front();
  if (t >= times.back()) return values.back();

  // times[i0] <= t < times[i1].
  const size_t i1 = static_cast<size_t>(std::upper_bound(times.begin(), times.end(), t) - times.begin());
  const size_t i0 = i1 - 1;
  const Eigen::VectorXd& v0 = values[i0];
  const Eigen::VectorXd& v1 = values[i1];
  if (t == times[i0] || interpolation == Interpolation::kStep) return v0;

  const Eigen::ArrayXd lo = v0.array().min(v1.array());
  const Eigen::ArrayXd hi = v0.array().max(v1.array());
  const double h = times[i1] - times[i0];
  const double s = (t - times[i0]) / h;
  // Blending with weights (1-s, s) rather than v0 + s*(v1-v0) cannot overflow for huge values;
  // the clamp removes any rounding past the keys.
  const Eigen::ArrayXd linear = ((1.0 - s) * v0.array() + s * v1.array()).max(lo).min(hi);
  if (interpolation == Interpolation::kLinear) return linear.matrix();

  const size_t last = times.size() - 1;
  auto tangent = [&](size_t i) -> Eigen::ArrayXd {
    const size_t a = i == 0 ? 0 : i - 1;
    const size_t b = i == last ? last : i + 1;
    return (values[b].array() - values[a].array()) / (times[b] - times[a]);
  };
  const double s2 = s * s;
  const double s3 = s2 * s;
  const double h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
  const double h10 = s3 - 2.0 * s2 + s;
  const double h01 = -2.0 * s3 + 3.0 * s2;
  const double h11 = s3 - s2;
  Eigen::ArrayXd cubic = h00 * v0.array() + (h10 * h) * tangent(i0) + h01 * v1.array() + (h11 * h) * tangent(i1);
  cubic = cubic.max(lo).min(hi);
  // Differences of huge values can overflow to Inf/NaN; fall back to the linear blend there.
  for (Eigen::Index k = 0; k < cubic.size(); ++k) {
    if (!std::isfinite(cubic[k])) cubic[k] = linear[k];
  }
  return cubic.matrix();
}

void Script::Validate() const {
  const std::string prefix = SourcePrefix(*this) + ": ";
  auto fail = [&](const std::string& what) { throw InputError(prefix + what); };
  if (!std::isfinite(fps) || !(fps > 0.0)) fail("fps must be finite and > 0, found " + FormatDouble(fps));
  if (!face.empty() && !IsValidName(face)) {
    fail("face name " + Quote(face) + " must not contain whitespace or '#'");
  }
  if (!ParseInterpolation(InterpolationName(interpolation))) fail("invalid interpolation value");
  if (dof_names.empty()) fail("no DOF names");
  std::unordered_set<std::string_view> seen;
  for (const std::string& name : dof_names) {
    if (!IsValidName(name)) {
      fail("DOF name " + Quote(name) + " must be non-empty without whitespace or '#'");
    }
    if (!seen.insert(name).second) fail("duplicate DOF name " + Quote(name));
  }
  if (times.size() != values.size()) {
    fail(std::to_string(times.size()) + " key times but " + std::to_string(values.size()) + " value vectors");
  }
  if (times.empty()) fail("no keyframes");
  for (size_t i = 0; i < times.size(); ++i) {
    const std::string key = "key " + std::to_string(i);
    if (!std::isfinite(times[i])) fail(key + ": time must be finite (NaN/Inf not allowed)");
    if (i > 0 && !(times[i] > times[i - 1])) {
      fail(key + ": time " + FormatDouble(times[i]) + " is not after the previous key's " + FormatDouble(times[i - 1]));
    }
    if (values[i].size() != static_cast<Eigen::Index>(dof_names.size())) {
      fail(key + ": expected " + std::to_string(dof_names.size()) + " values, found " +
           std::to_string(values[i].size()));
    }
    if (!values[i].allFinite()) fail(key + ": NaN/Inf not allowed in values");
  }
}

void Script::AddKey(double t, const Eigen::VectorXd& v) {
  const std::string prefix = SourcePrefix(*this) + ": AddKey: ";
  if (!std::isfinite(t)) throw InputError(prefix + "time must be finite");
  if (!times.empty() && !(t > times.back())) {
    throw InputError(prefix + "time " + FormatDouble(t) + " is not after the previous key's " +
                     FormatDouble(times.back()));
  }
  if (v.size() != static_cast<Eigen::Index>(dof_names.size())) {
    throw InputError(prefix + "expected " + std::to_string(dof_names.size()) + " values, found " +
                     std::to_string(v.size()));
  }
  if (!v.allFinite()) throw InputError(prefix + "NaN/Inf not allowed in values");
  times.push_back(t);
  values.push_back(v);
}

Script ReadScript(std::istream& in, const std::string& source_name) { return ScriptParser(in, source_name).Parse(); }

Script LoadScript(const std::filesystem::path& path) {
  std::istringstream in(ReadTextFile(path));
  return ReadScript(in, path.string());
}

std::string FormatScript(const Script& script) {
  script.Validate();
  std::string out;
  out += std::string(kMagic) + " " + std::to_string(kFormatVersion) + "\n";
  out += "fps " + FormatDouble(script.fps) + "\n";
  if (!script.face.empty()) out += "face " + script.face + "\n";
  out += "interpolation " + std::string(InterpolationName(script.interpolation)) + "\n";
  out += "dofs";
  for (const std::string& name : script.dof_names) out += " " + name;
  out += "\n# time_s  values in the order of `dofs`\n";
  for (size_t i = 0; i < script.times.size(); ++i) {
    out += FormatDouble(script.times[i]);
    for (const double x : script.values[i]) {
      out += ' ';
      out += FormatDouble(x);
    }
    out += '\n';
  }
  return out;
}

void SaveScript(const Script& script, const std::filesystem::path& path) {
  WriteFileAtomic(path, FormatScript(script));
}

std::vector<int> MapScriptDofs(const Script& script, const std::vector<std::string>& face_dof_names) {
  std::unordered_map<std::string_view, int> face_index;
  for (size_t i = 0; i < face_dof_names.size(); ++i) {
    face_index.emplace(face_dof_names[i], static_cast<int>(i));
  }
  std::vector<int> mapping;
  mapping.reserve(script.dof_names.size());
  for (const std::string& name : script.dof_names) {
    const auto it = face_index.find(name);
    if (it == face_index.end()) {
      std::string where = SourcePrefix(script);
      if (script.dofs_line > 0) where += ":" + std::to_string(script.dofs_line);
      const std::string face = script.face.empty() ? "the face" : "the face " + Quote(script.face);
      throw InputError(where + ": unknown DOF " + Quote(name) + "; " + face +
                       (face_dof_names.empty() ? " has no DOFs" : " has: " + JoinNames(face_dof_names)));
    }
    mapping.push_back(it->second);
  }
  return mapping;
}

Eigen::VectorXd SampleFaceDofs(const Script& script, const std::vector<int>& mapping, int face_dof_count, double t) {
  const std::string prefix = SourcePrefix(script) + ": SampleFaceDofs: ";
  if (mapping.size() != script.dof_names.size()) {
    throw InputError(prefix + "mapping has " + std::to_string(mapping.size()) + " entries for " +
                     std::to_string(script.dof_names.size()) + " script DOFs");
  }
  if (face_dof_count < 0) throw InputError(prefix + "negative face DOF count");
  const Eigen::VectorXd sample = script.Sample(t);
  if (sample.size() != static_cast<Eigen::Index>(mapping.size())) {
    throw InputError(prefix + "keyframe has " + std::to_string(sample.size()) + " values for " +
                     std::to_string(mapping.size()) + " script DOFs");
  }
  Eigen::VectorXd face = Eigen::VectorXd::Zero(face_dof_count);
  for (size_t i = 0; i < mapping.size(); ++i) {
    if (mapping[i] < 0 || mapping[i] >= face_dof_count) {
      throw InputError(prefix + "mapping[" + std::to_string(i) + "] = " + std::to_string(mapping[i]) +
                       " is outside the face's " + std::to_string(face_dof_count) + " DOFs");
    }
    face[mapping[i]] = sample[static_cast<Eigen::Index>(i)];
  }
  return face;
}

}  // namespace facecap
