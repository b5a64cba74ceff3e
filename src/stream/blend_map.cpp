#include "stream/blend_map.h"

#include <algorithm>
#include <cmath>

#include "muscle/face_io.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/json_util.h"

namespace facecap {

BlendMap ParseBlendMap(const std::string& text, const std::string& source) {
  const Json doc = ParseJson(text, source);
  CheckFormat(doc, "facecap.blendmap", 1, source);
  const Json& entries = Field(doc, "entries", source);
  if (!entries.is_object()) throw InputError(source + ": entries: expected an object DOF name → list");
  BlendMap map;
  map.source = source;
  for (const auto& [dof, list] : entries.items()) {
    const std::string where = source + ": entries." + dof;
    if (dof.empty()) throw InputError(source + ": entries: empty DOF name");
    if (!list.is_array()) throw InputError(where + ": expected a list of {\"blendshape\", \"weight\"}");
    std::vector<BlendMapEntry>& out = map.entries[dof];
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string at = where + "[" + std::to_string(i) + "]";
      if (!list[i].is_object()) throw InputError(at + ": expected {\"blendshape\": NAME, \"weight\": W}");
      BlendMapEntry e;
      e.blendshape = GetString(list[i], "blendshape", at);
      if (e.blendshape.empty()) throw InputError(at + ".blendshape: must not be empty");
      e.weight = GetNumberOr(list[i], "weight", 1.0, at);
      if (!std::isfinite(e.weight)) throw InputError(at + ".weight: must be finite");
      out.push_back(e);
    }
  }
  if (map.entries.empty()) throw InputError(source + ": entries: no DOF is mapped");
  return map;
}

BlendMap LoadBlendMap(const std::filesystem::path& path) { return ParseBlendMap(ReadTextFile(path), path.string()); }

std::filesystem::path DefaultBlendMapPath() { return AssetsDir() / "stream" / "blendmap.json"; }

BoundBlendMap::BoundBlendMap(const BlendMap& map, const FaceModel& face) {
  const std::vector<Dof> dofs = face.Dofs();
  for (const Dof& d : dofs) {
    dof_min_.push_back(d.min);
    dof_max_.push_back(d.max);
  }
  // A map onto ARKit's names sends all 52 in ARKit's order, those it does not drive as 0
  // (receivers then see every channel every frame), then any names of its own.
  bool arkit = false;
  for (const auto& [name, list] : map.entries) {
    for (const BlendMapEntry& e : list) arkit |= IsArkitBlendshape(e.blendshape);
  }
  if (arkit) names_ = ArkitBlendshapeNames();
  // Face DOF order, so the blendshape order is stable across map files listing DOFs differently.
  for (int d = 0; d < static_cast<int>(dofs.size()); ++d) {
    const auto it = map.entries.find(dofs[static_cast<size_t>(d)].name);
    if (it == map.entries.end()) continue;
    for (const BlendMapEntry& e : it->second) {
      auto pos = std::find(names_.begin(), names_.end(), e.blendshape);
      if (pos == names_.end()) pos = names_.insert(names_.end(), e.blendshape);
      terms_.push_back({d, static_cast<int>(pos - names_.begin()), e.weight});
    }
  }
  for (const auto& [name, list] : map.entries) {
    if (face.DofIndex(name) < 0) unmatched_.push_back(name);
  }
  if (terms_.empty()) {
    throw InputError(map.source + ": no entry names a DOF of the face '" + face.name + "' (its DOFs are e.g. '" +
                     (dofs.empty() ? std::string() : dofs.front().name) + "'); write a mapping for this face");
  }
}

const std::vector<std::string>& ArkitBlendshapeNames() {
  // ARFaceAnchor.BlendShapeLocation's raw values, in the order Apple's documentation lists them
  // by region (eyes, jaw, mouth, brows, cheeks, nose, tongue).
  static const std::vector<std::string> kNames = {"eyeBlinkLeft",      "eyeLookDownLeft",    "eyeLookInLeft",
                                                  "eyeLookOutLeft",    "eyeLookUpLeft",      "eyeSquintLeft",
                                                  "eyeWideLeft",       "eyeBlinkRight",      "eyeLookDownRight",
                                                  "eyeLookInRight",    "eyeLookOutRight",    "eyeLookUpRight",
                                                  "eyeSquintRight",    "eyeWideRight",       "jawForward",
                                                  "jawLeft",           "jawRight",           "jawOpen",
                                                  "mouthClose",        "mouthFunnel",        "mouthPucker",
                                                  "mouthLeft",         "mouthRight",         "mouthSmileLeft",
                                                  "mouthSmileRight",   "mouthFrownLeft",     "mouthFrownRight",
                                                  "mouthDimpleLeft",   "mouthDimpleRight",   "mouthStretchLeft",
                                                  "mouthStretchRight", "mouthRollLower",     "mouthRollUpper",
                                                  "mouthShrugLower",   "mouthShrugUpper",    "mouthPressLeft",
                                                  "mouthPressRight",   "mouthLowerDownLeft", "mouthLowerDownRight",
                                                  "mouthUpperUpLeft",  "mouthUpperUpRight",  "browDownLeft",
                                                  "browDownRight",     "browInnerUp",        "browOuterUpLeft",
                                                  "browOuterUpRight",  "cheekPuff",          "cheekSquintLeft",
                                                  "cheekSquintRight",  "noseSneerLeft",      "noseSneerRight",
                                                  "tongueOut"};
  return kNames;
}

bool IsArkitBlendshape(const std::string& name) {
  const std::vector<std::string>& names = ArkitBlendshapeNames();
  return std::find(names.begin(), names.end(), name) != names.end();
}

Eigen::VectorXd BoundBlendMap::Evaluate(const Eigen::VectorXd& dofs) const {
  Eigen::VectorXd out = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(names_.size()));
  for (const Term& t : terms_) {
    const double v = dofs[t.dof];
    const double lo = dof_min_[static_cast<size_t>(t.dof)];
    const double hi = dof_max_[static_cast<size_t>(t.dof)];
    double n = 0.0;
    if (v > 0.0 && hi > 0.0) n = std::min(v / hi, 1.0);
    if (v < 0.0 && lo < 0.0) n = std::max(v / -lo, -1.0);
    out[t.shape] += t.weight * n;
  }
  return out.cwiseMax(0.0).cwiseMin(1.0);
}

}  // namespace facecap
