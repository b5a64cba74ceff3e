#include "muscle/presets.h"

#include <cmath>

#include "muscle/face_model.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/json_util.h"

namespace facecap {

int ExpressionPresets::Index(const std::string& name) const {
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<int>(i);
  }
  return -1;
}

void ExpressionPresets::Set(const std::string& name, const Eigen::VectorXd& values) {
  const int i = Index(name);
  if (i >= 0) {
    dofs[i] = values;
  } else {
    names.push_back(name);
    dofs.push_back(values);
  }
}

ExpressionPresets LoadPresets(const std::filesystem::path& path, const FaceModel& face) {
  const std::string source = path.string();
  const Json doc = ParseJson(ReadTextFile(path), source);
  CheckFormat(doc, "facecap.presets", 1, source);
  const Json& list = Field(doc, "presets", source);
  if (!list.is_object()) throw InputError(source + ".presets: expected an object of presets");
  const std::vector<Dof> dofs = face.Dofs();
  ExpressionPresets out;
  for (const auto& [name, values] : list.items()) {
    const std::string where = source + ".presets." + name;
    if (!values.is_object()) throw InputError(where + ": expected {DOF: value, ...}");
    Eigen::VectorXd v = face.NeutralDofs();
    for (const auto& [dof, value] : values.items()) {
      const int index = face.DofIndex(dof);
      if (index < 0) {
        throw InputError(where + ": unknown DOF '" + dof + "' for face '" + face.name + "'");
      }
      if (!value.is_number() || !std::isfinite(value.get<double>())) {
        throw InputError(where + "." + dof + ": expected a finite number");
      }
      const double x = value.get<double>();
      const Dof& d = dofs[index];
      if (x < d.min - 1e-9 || x > d.max + 1e-9) {
        throw InputError(where + "." + dof + ": " + std::to_string(x) + " is outside [" + std::to_string(d.min) + ", " +
                         std::to_string(d.max) + "]");
      }
      v[index] = x;
    }
    out.Set(name, v);
  }
  if (out.Index("neutral") < 0) out.Set("neutral", face.NeutralDofs());
  // Standard expressions first, in their usual order, then any others as the file names them.
  ExpressionPresets ordered;
  for (const std::string& name : StandardExpressionNames()) {
    if (const int i = out.Index(name); i >= 0) ordered.Set(name, out.dofs[i]);
  }
  for (size_t i = 0; i < out.names.size(); ++i) {
    if (ordered.Index(out.names[i]) < 0) ordered.Set(out.names[i], out.dofs[i]);
  }
  return ordered;
}

void SavePresets(const ExpressionPresets& presets, const FaceModel& face, const std::filesystem::path& path) {
  const std::vector<std::string> dof_names = face.DofNames();
  Json doc;
  doc["format"] = "facecap.presets";
  doc["version"] = 1;
  doc["presets"] = Json::object();
  for (size_t p = 0; p < presets.names.size(); ++p) {
    Json values = Json::object();
    const Eigen::VectorXd& v = presets.dofs[p];
    for (int i = 0; i < v.size() && i < static_cast<int>(dof_names.size()); ++i) {
      if (v[i] != 0.0) values[dof_names[i]] = v[i];
    }
    doc["presets"][presets.names[p]] = values;
  }
  WriteFileAtomic(path, doc.dump(2) + "\n");
}

}  // namespace facecap

namespace facecap {

Script ExpressionPerformance(const FaceModel& face, const ExpressionPresets& presets,
                             const std::vector<std::string>& names, double ramp_s, double hold_s) {
  std::vector<std::string> order = names;
  if (order.empty()) {
    for (const std::string& n : presets.names) {
      if (n != "neutral") order.push_back(n);
    }
  }
  if (!(ramp_s > 0.0 && hold_s >= 0.0)) {
    throw InputError("expression performance: ramp must be > 0 s and hold >= 0 s");
  }
  Script script;
  script.fps = 30.0;
  script.face = face.name;
  script.dof_names = face.DofNames();
  const Eigen::VectorXd neutral = face.NeutralDofs();
  double t = 0.0;
  script.AddKey(t, neutral);
  script.AddKey(t += 1.0, neutral);
  for (const std::string& name : order) {
    const int p = presets.Index(name);
    if (p < 0) throw InputError("expression performance: face '" + face.name + "' has no preset '" + name + "'");
    script.AddKey(t += ramp_s, presets.dofs[p]);
    if (hold_s > 0.0) script.AddKey(t += hold_s, presets.dofs[p]);
    script.AddKey(t += ramp_s, neutral);
  }
  return script;
}

}  // namespace facecap
