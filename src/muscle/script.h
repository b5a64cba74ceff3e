// Muscle-parameter scripts (`*.fcs`): a performance encoded as face DOF values over time
// (method.md §10; the text format is specified in docs/formats.md, "Muscle-parameter script").
//
// A script is a header (format version, nominal frame rate, face model, DOF names in order) and
// one keyframe row per time, interpolated by step, linear or clamped Catmull–Rom between keys.
// It is what "export" writes from a capture and what playback reads. Times are in seconds; the
// values are in each DOF's own units (muscle contractions, jaw rotation…), as named by the face.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <iosfwd>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace facecap {

enum class Interpolation { kStep, kLinear, kCubic };

// "step", "linear" or "cubic" — the spelling used in the file.
std::string_view InterpolationName(Interpolation interpolation);
// The inverse of InterpolationName; nullopt for any other spelling.
std::optional<Interpolation> ParseInterpolation(std::string_view name);

struct Script {
  double fps = 30.0;  // Nominal frame rate (> 0), for players and exporters; keys need not sit on
                      // frames.
  std::string face;   // Face model name, e.g. "default" or "geoface"; may be empty (unnamed).
  Interpolation interpolation = Interpolation::kLinear;
  std::vector<std::string> dof_names;   // Unique, non-empty, no whitespace or '#'.
  std::vector<double> times;            // Seconds, strictly increasing, finite.
  std::vector<Eigen::VectorXd> values;  // One per time, each of size dof_names.size(), finite.

  // Where the script came from, for messages: the source name given to ReadScript (a path for
  // LoadScript) and the 1-based line of its `dofs` header. Empty / 0 for scripts built in code.
  std::string source_name;
  int dofs_line = 0;

  // Last time minus first time; 0 for a single key (and for an empty script).
  double Duration() const;

  // The DOF values at time `t` (seconds), with `t` clamped to [first time, last time]. At a key
  // time every interpolation returns that key's values exactly. kStep holds the previous key;
  // kLinear blends the two keys around t; kCubic is Catmull–Rom on the (possibly non-uniform)
  // key times, tangents (p[i+1] - p[i-1]) / (t[i+1] - t[i-1]) inside and one-sided differences at
  // the ends, each result clamped per DOF to the [min, max] of the two keys it lies between, so it
  // never overshoots. Requires at least one key; throws InputError for NaN `t` or no keys.
  Eigen::VectorXd Sample(double t) const;

  // Throws InputError describing the first problem (prefixed by source_name when set).
  void Validate() const;

  // Appends a key. Throws InputError if `v` has the wrong size or non-finite entries, or `t` is
  // not finite or not after the last time.
  void AddKey(double t, const Eigen::VectorXd& v);
};

// Parses a script. `source_name` (usually the path) starts every message, as
// "<source>:<line>: <what>". Throws InputError on the first problem found.
Script ReadScript(std::istream& in, const std::string& source_name);
// Reads and parses the file at `path`; throws InputError naming the path.
Script LoadScript(const std::filesystem::path& path);

// The script as text. Numbers are written in the shortest form that reads back to the same
// double, so FormatScript → ReadScript reproduces every value exactly. Validates first.
std::string FormatScript(const Script& script);
// Validates, then writes FormatScript(script) with WriteFileAtomic.
void SaveScript(const Script& script, const std::filesystem::path& path);

// For each script DOF, its index in `face_dof_names`. Throws InputError
// "<source>:<dofs line>: unknown DOF 'x'; the face 'F' has: a, b, c" for a name the face lacks.
std::vector<int> MapScriptDofs(const Script& script, const std::vector<std::string>& face_dof_names);

// Samples the script at `t` into a full face DOF vector of size `face_dof_count`, placing each
// script DOF at mapping[i] (from MapScriptDofs); DOFs the script does not list are 0.
Eigen::VectorXd SampleFaceDofs(const Script& script, const std::vector<int>& mapping, int face_dof_count, double t);

}  // namespace facecap
