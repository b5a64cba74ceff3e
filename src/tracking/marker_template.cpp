#include "tracking/marker_template.h"

#include <set>

#include "util/error.h"
#include "util/file_util.h"
#include "util/json_util.h"

namespace facecap {

std::vector<int> MarkerTemplate::AnchorIndices() const {
  std::vector<int> out;
  for (int i = 0; i < size(); ++i) {
    if (markers[i].anchor) out.push_back(i);
  }
  return out;
}

int MarkerTemplate::Index(const std::string& name) const {
  for (int i = 0; i < size(); ++i) {
    if (markers[i].name == name) return i;
  }
  return -1;
}

void MarkerTemplate::Validate() const {
  std::set<std::string> names;
  for (const TemplateMarker& m : markers) {
    if (m.name.empty()) throw InputError("template: a marker has no name");
    if (!names.insert(m.name).second) throw InputError("template: duplicate marker '" + m.name + "'");
    if (!m.layout.allFinite()) throw InputError("template: marker '" + m.name + "' layout not finite");
  }
  if (AnchorIndices().size() < 3) {
    throw InputError("template: needs at least 3 anchor markers to build the head frame, has " +
                     std::to_string(AnchorIndices().size()));
  }
  if (neutral.valid && neutral.in_head.cols() != size()) {
    throw InputError("template: the neutral reference has " + std::to_string(neutral.in_head.cols()) +
                     " markers, the template " + std::to_string(size()));
  }
  if (neutral.valid && neutral.axis_spread_mm.size() > 0 && neutral.axis_spread_mm.cols() != size()) {
    throw InputError("template: the neutral reference has a per-axis spread for " +
                     std::to_string(neutral.axis_spread_mm.cols()) + " markers, the template " +
                     std::to_string(size()));
  }
}

std::string MarkerTemplate::ToJson() const {
  Json doc;
  doc["format"] = "facecap.template";
  doc["version"] = 1;
  doc["face"] = face;
  doc["rig"] = rig_id;
  doc["markers"] = Json::array();
  for (int i = 0; i < size(); ++i) {
    const TemplateMarker& m = markers[i];
    Json j = {{"name", m.name},
              {"role", m.anchor ? "anchor" : "expression"},
              {"vertex", m.vertex},
              {"colour_yuv", m.colour_yuv},
              {"layout", FromVec3(m.layout)}};
    if (neutral.valid) {
      j["neutral_in_head"] = FromVec3(neutral.in_head.col(i));
      j["neutral_spread_mm"] = neutral.spread_mm[i];
      if (neutral.axis_spread_mm.cols() == size())
        j["neutral_axis_spread_mm"] = FromVec3(neutral.axis_spread_mm.col(i));
    }
    doc["markers"].push_back(j);
  }
  if (neutral.valid) doc["neutral_frames"] = neutral.frames;
  return doc.dump(1) + "\n";
}

MarkerTemplate MarkerTemplate::FromJson(const std::string& text, const std::string& source) {
  const Json doc = ParseJson(text, source);
  CheckFormat(doc, "facecap.template", 1, source);
  MarkerTemplate t;
  t.face = GetStringOr(doc, "face", "", source);
  t.rig_id = GetStringOr(doc, "rig", "", source);
  const Json& list = Field(doc, "markers", source);
  if (!list.is_array()) throw InputError(source + ".markers: expected an array");
  bool has_neutral = !list.empty();
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string where = source + ".markers[" + std::to_string(i) + "]";
    TemplateMarker m;
    m.name = GetString(list[i], "name", where);
    const std::string role = GetStringOr(list[i], "role", "expression", where);
    if (role != "anchor" && role != "expression") {
      throw InputError(where + ".role: \"" + role + "\" is not \"anchor\" or \"expression\"");
    }
    m.anchor = role == "anchor";
    m.vertex = HasField(list[i], "vertex") ? GetInt(list[i], "vertex", where) : -1;
    if (HasField(list[i], "colour_yuv")) {
      const Eigen::Vector3d c = GetVec3(list[i], "colour_yuv", where);
      if ((c.array() < 0.0).any() || (c.array() > 255.0).any()) {
        throw InputError(where + ".colour_yuv: expected Y, U, V in 0..255");
      }
      for (int k = 0; k < 3; ++k) m.colour_yuv[k] = static_cast<int>(c[k]);
    }
    m.layout = HasField(list[i], "layout") ? GetVec3(list[i], "layout", where) : Eigen::Vector3d::Zero();
    has_neutral = has_neutral && HasField(list[i], "neutral_in_head");
    t.markers.push_back(m);
  }
  if (has_neutral) {
    t.neutral.valid = true;
    t.neutral.in_head.resize(3, t.size());
    t.neutral.spread_mm.resize(t.size());
    int with_axes = 0;
    for (int i = 0; i < t.size(); ++i) with_axes += HasField(list[i], "neutral_axis_spread_mm");
    if (with_axes != 0 && with_axes != t.size()) {
      throw InputError(source + ": " + std::to_string(with_axes) + " of " + std::to_string(t.size()) +
                       " markers have neutral_axis_spread_mm; give it for every marker or none");
    }
    const bool axes = with_axes == t.size() && t.size() > 0;
    if (axes) t.neutral.axis_spread_mm.resize(3, t.size());
    for (int i = 0; i < t.size(); ++i) {
      const std::string where = source + ".markers[" + std::to_string(i) + "]";
      t.neutral.in_head.col(i) = GetVec3(list[i], "neutral_in_head", where);
      t.neutral.spread_mm[i] = GetNumberOr(list[i], "neutral_spread_mm", 0.0, where);
      if (axes) {
        t.neutral.axis_spread_mm.col(i) = GetVec3(list[i], "neutral_axis_spread_mm", where);
        if (!(t.neutral.axis_spread_mm.col(i).array() >= 0.0).all()) {
          throw InputError(where + ".neutral_axis_spread_mm: a spread cannot be negative (or NaN)");
        }
      }
    }
    t.neutral.frames = HasField(doc, "neutral_frames") ? GetInt(doc, "neutral_frames", source) : 0;
  }
  try {
    t.Validate();
  } catch (const InputError& e) {
    throw InputError(source + ": " + e.what());
  }
  return t;
}

void MarkerTemplate::Save(const std::filesystem::path& path) const { WriteFileAtomic(path, ToJson()); }

MarkerTemplate MarkerTemplate::Load(const std::filesystem::path& path) {
  return FromJson(ReadTextFile(path), path.string());
}

}  // namespace facecap
