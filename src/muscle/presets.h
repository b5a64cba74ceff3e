// Expression presets (method.md §9): neutral and the six universal expressions as DOF vectors
// of a face, read from and written to `presets.json` (docs/formats.md, "facecap.presets").
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

namespace facecap {

class FaceModel;

inline const std::vector<std::string>& StandardExpressionNames() {
  static const std::vector<std::string> kNames = {"neutral", "happiness", "sadness", "surprise",
                                                  "fear",    "disgust",   "anger"};
  return kNames;
}

struct ExpressionPresets {
  std::vector<std::string> names;
  std::vector<Eigen::VectorXd> dofs;  // one full DOF vector of the face per name

  int Index(const std::string& name) const;  // −1 when absent
  // Adds or replaces a preset.
  void Set(const std::string& name, const Eigen::VectorXd& values);
};

// Reads presets for `face`; DOFs not named are 0; an unknown DOF name or a value outside the
// DOF's bounds is an InputError naming the file, preset and DOF.
ExpressionPresets LoadPresets(const std::filesystem::path& path, const FaceModel& face);
void SavePresets(const ExpressionPresets& presets, const FaceModel& face, const std::filesystem::path& path);

}  // namespace facecap

#include "muscle/script.h"

namespace facecap {

// A performance of the named presets in turn (all but neutral when `names` is empty): for each,
// neutral → apex over `ramp_s`, hold `hold_s`, back to neutral over `ramp_s`, after a first
// neutral second. Linear interpolation between keys.
Script ExpressionPerformance(const FaceModel& face, const ExpressionPresets& presets,
                             const std::vector<std::string>& names = {}, double ramp_s = 1.0, double hold_s = 1.0);

}  // namespace facecap
