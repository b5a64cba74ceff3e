#include "pipeline/import.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "interchange/wide_csv.h"
#include "pipeline/performance_writer.h"
#include "util/error.h"
#include "util/file_util.h"

namespace facecap {
namespace {

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())) - 1));
  return v[std::max<std::size_t>(k, 0)];
}

std::string Join(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

}  // namespace

MarkerMap MarkerMap::FromJson(const std::string& text, const std::string& source) {
  const Json doc = ParseJson(text, source);
  CheckFormat(doc, "facecap.marker_map", 1, source);
  const Json& markers = Field(doc, "markers", source);
  if (!markers.is_object() || markers.empty()) {
    throw InputError(source + ": markers: expected an object {\"facecap marker\": \"marker in the file\", …}");
  }
  MarkerMap map;
  std::set<std::string> external;
  for (auto it = markers.begin(); it != markers.end(); ++it) {
    if (!it.value().is_string() || it.value().get<std::string>().empty()) {
      throw InputError(source + ": markers." + it.key() + ": expected the name of a marker in the trajectory file");
    }
    const std::string e = it.value().get<std::string>();
    if (!external.insert(e).second) throw InputError(source + ": markers: '" + e + "' plays two facecap markers");
    map.facecap_to_external.emplace_back(it.key(), e);
  }
  return map;
}

MarkerMap MarkerMap::Load(const std::filesystem::path& path) { return FromJson(ReadTextFile(path), path.string()); }

std::string MarkerMap::ToJson() const {
  Json m = Json::object();
  for (const auto& [f, e] : facecap_to_external) m[f] = e;
  return Json{{"format", "facecap.marker_map"}, {"version", 1}, {"markers", m}}.dump(2) + "\n";
}

Json ImportSummary::ToJson() const {
  return {{"frames", frames},
          {"markers_used", markers_used},
          {"rate_hz", rate_hz},
          {"neutral_frames", {neutral_first, neutral_last}},
          {"ik_residual_mm_median", ik_residual_mm_median},
          {"ik_residual_mm_p95", ik_residual_mm_p95},
          {"gaps_filled", gaps_filled},
          {"head_frame_lost", head_frame_lost}};
}

ImportSummary ImportTrajectories(const MarkerTrajectories& t, const std::string& source, const MarkerMap& map,
                                 const std::filesystem::path& out_dir, const ImportOptions& options) {
  t.Validate(source);
  if (t.frames() == 0) throw InputError(source + ": no frames");
  const LoadedFace loaded = LoadFace(options.face);
  const std::vector<MarkerSpec>& all = loaded.face.rig.markers;

  // The face with only the markers the map drives, in the face's order.
  std::vector<int> external;  // per driven marker: its column in the file
  LoadedFace face = loaded;
  face.face.rig.markers.clear();
  std::vector<std::string> face_names;
  for (const MarkerSpec& m : all) face_names.push_back(m.name);
  for (const auto& [f, e] : map.facecap_to_external) {
    if (std::find(face_names.begin(), face_names.end(), f) == face_names.end()) {
      throw InputError("marker map: face '" + loaded.face.name + "' has no marker '" + f + "' (it has " +
                       Join(face_names) + ")");
    }
    if (t.Index(e) < 0) {
      throw InputError("marker map: " + source + " has no marker '" + e + "' (for '" + f + "'); it has " + Join(t.names));
    }
  }
  for (const MarkerSpec& m : all) {
    const auto it = std::find_if(map.facecap_to_external.begin(), map.facecap_to_external.end(),
                                 [&](const auto& p) { return p.first == m.name; });
    if (it == map.facecap_to_external.end()) continue;
    const int col = t.Index(it->second);
    bool seen = false;
    for (int f = 0; f < t.frames() && !seen; ++f) seen = t.valid[f][col];
    if (!seen) {
      throw InputError(source + ": marker '" + it->second + "' (facecap '" + m.name +
                       "') has no valid sample; leave it out of the marker map");
    }
    face.face.rig.markers.push_back(m);
    external.push_back(col);
  }
  int anchors = 0;
  for (const MarkerSpec& m : face.face.rig.markers) anchors += m.role == MarkerRole::kAnchor;
  if (anchors < 3) {
    std::vector<std::string> names;
    for (const MarkerSpec& m : all) {
      if (m.role == MarkerRole::kAnchor) names.push_back(m.name);
    }
    throw InputError("marker map: " + std::to_string(anchors) + " anchors mapped; the head frame needs at least 3 of " +
                     Join(names));
  }
  const int n = static_cast<int>(external.size());
  auto frame_markers = [&](int f, Eigen::Matrix3Xd* world, std::vector<bool>* found) {
    world->resize(3, n);
    found->assign(static_cast<std::size_t>(n), false);
    for (int k = 0; k < n; ++k) {
      world->col(k) = t.positions_mm[f].col(external[k]);
      (*found)[k] = t.valid[f][external[k]];
    }
  };

  PipelineOptions po = options.pipeline;
  po.fps = t.rate_hz;
  ImportSummary s;
  s.rate_hz = t.rate_hz;
  s.markers_used = n;
  Eigen::Matrix3Xd world;
  std::vector<bool> found;

  // The pipelines below run ProcessMarkers only: their rig and colour predicate are never used.
  // Pass 1: the neutral reference.
  int first = 0, last = t.frames() - 1;
  const bool range = options.neutral_first >= 0 || options.neutral_last >= 0;
  if (range) {
    first = options.neutral_first;
    last = options.neutral_last;
    if (first < 0 || last < first || last >= t.frames()) {
      throw InputError("neutral frames " + std::to_string(options.neutral_first) + "–" + std::to_string(options.neutral_last) +
                       ": expected FIRST-LAST with 0 ≤ FIRST ≤ LAST < " + std::to_string(t.frames()) + " (the file's frames)");
    }
    if (last == first) throw InputError("neutral frames: give at least 2 frames");
    po.neutral_seconds = (last - first + 1) / t.rate_hz;
  }
  NeutralReference neutral;
  std::string status;
  int neutral_end = last;
  {
    Pipeline p(&face, StereoRig::PaperDefault(), ColourPredicate::DefaultBlue(), TemplateForFace(face.face), po);
    for (int f = first; f <= last; ++f) {
      frame_markers(f, &world, &found);
      const FrameRecord r = p.ProcessMarkers(world, found, t.time_s[f]);
      status = r.status;
      if (p.neutral().valid) {
        neutral_end = f;
        break;
      }
    }
    if (!p.neutral().valid) {
      throw InputError(source + ": " +
                       (range ? "frames " + std::to_string(first) + "–" + std::to_string(last) + " give no neutral"
                              : std::string("no still neutral stretch found")) +
                       " (" + status + "); give frames where the face is still and neutral with --neutral-frames");
    }
    neutral = p.neutral();
  }
  s.neutral_last = neutral_end;
  s.neutral_first = range ? first : std::max(0, neutral_end - neutral.frames + 1);

  // Pass 2: every frame against that neutral.
  Pipeline pipeline(&face, StereoRig::PaperDefault(), ColourPredicate::DefaultBlue(), TemplateForFace(face.face), po);
  pipeline.SetNeutral(neutral);
  PerformanceWriter writer(face.face, pipeline.marker_template(), t.rate_hz);
  for (int f = 0; f < t.frames(); ++f) {
    frame_markers(f, &world, &found);
    const FrameRecord r = pipeline.ProcessMarkers(world, found, t.time_s[f]);
    for (bool ok : found) s.gaps_filled += !ok;
    s.head_frame_lost += r.status.find("head frame lost") != std::string::npos;
    writer.Add(f, r);
  }
  s.frames = t.frames();
  s.ik_residual_mm_median = Percentile(writer.ik_residuals_mm(), 0.5);
  s.ik_residual_mm_p95 = Percentile(writer.ik_residuals_mm(), 0.95);
  writer.Write(out_dir, pipeline);
  WriteFileAtomic(out_dir / "summary.json", s.ToJson().dump(2) + "\n");
  return s;
}

MarkerTrajectories LoadProcessedMarkers(const std::filesystem::path& dir) {
  const std::filesystem::path csv = dir / "markers.csv";
  if (!std::filesystem::is_directory(dir)) throw InputError(dir.string() + ": not a folder (expected a process output or session folder)");
  if (!std::filesystem::exists(csv)) {
    throw InputError(dir.string() + ": no markers.csv; process the session first (facecap-cli process " + dir.string() +
                     " --out OUT) and export OUT");
  }
  return ReadWideCsv(csv);
}

}  // namespace facecap
