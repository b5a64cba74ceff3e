#include "pipeline/import.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <set>
#include <tuple>

#include "interchange/wide_csv.h"
#include "pipeline/performance_writer.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/stats.h"

namespace facecap {
namespace {

// Frame f's positions of the driven markers (3 × markers, mm) and which of them were measured.
void FrameMarkers(const MarkerTrajectories& t, const std::vector<int>& external, int f, Eigen::Matrix3Xd* world,
                  std::vector<bool>* found) {
  const auto n = static_cast<Eigen::Index>(external.size());
  world->resize(3, n);
  found->assign(static_cast<std::size_t>(n), false);
  for (Eigen::Index k = 0; k < n; ++k) {
    world->col(k) = t.positions_mm[f].col(external[k]);
    (*found)[k] = t.valid[f][external[k]];
  }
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
  Json pinned_dofs = Json::object();
  for (const auto& [name, fraction] : pinned.per_dof) pinned_dofs[name] = fraction;
  Json residuals = Json::object();
  for (const MarkerResidual& m : marker_residuals) residuals[m.marker] = {{"median", m.median_mm}, {"p95", m.p95_mm}};
  return {{"frames", frames},
          {"markers_used", markers_used},
          {"rate_hz", rate_hz},
          {"neutral_frames", {neutral_first, neutral_last}},
          {"ik_residual_mm_median", ik_residual_mm_median},
          {"ik_residual_mm_p95", ik_residual_mm_p95},
          {"gaps_filled", gaps_filled},
          {"head_frame_lost", head_frame_lost},
          {"performer", performer_model.SummaryJson(performer)},
          {"pinned_fraction", pinned.fraction},
          {"pinned_dofs", pinned_dofs},
          {"marker_residual_mm", residuals}};
}

namespace {

// A file checked against the map and the face, with its neutral reference found.
struct PreparedImport {
  LoadedFace face;            // the face with only the markers the map drives
  std::vector<int> external;  // per driven marker: its column in the file
  PipelineOptions pipeline;
  NeutralReference neutral;
  ImportSummary summary;  // frames, markers, rate and neutral filled in
};

PreparedImport Prepare(const MarkerTrajectories& t, const std::string& source, const MarkerMap& map,
                       const ImportOptions& options) {
  t.Validate(source);
  if (t.frames() == 0) throw InputError(source + ": no frames");
  const LoadedFace loaded = LoadFace(options.face);
  const std::vector<MarkerSpec>& all = loaded.face.rig.markers;

  PreparedImport prep{loaded, {}, options.pipeline, {}, {}};
  LoadedFace& face = prep.face;
  std::vector<int>& external = prep.external;
  face.face.rig.markers.clear();
  std::vector<std::string> face_names;
  face_names.reserve(all.size());
  for (const MarkerSpec& m : all) face_names.push_back(m.name);
  for (const auto& [f, e] : map.facecap_to_external) {
    if (std::find(face_names.begin(), face_names.end(), f) == face_names.end()) {
      throw InputError("marker map: face '" + loaded.face.name + "' has no marker '" + f + "' (it has " +
                       Join(face_names) + ")");
    }
    if (t.Index(e) < 0) {
      throw InputError("marker map: " + source + " has no marker '" + e + "' (for '" + f + "'); it has " +
                       Join(t.names));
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
  PipelineOptions& po = prep.pipeline;
  po.fps = t.rate_hz;
  ImportSummary& s = prep.summary;
  s.rate_hz = t.rate_hz;
  s.markers_used = static_cast<int>(external.size());
  s.frames = t.frames();

  // The pipelines run ProcessMarkers only: their rig and colour predicate are never used.
  int first = 0, last = t.frames() - 1;
  const bool range = options.neutral_first >= 0 || options.neutral_last >= 0;
  if (range) {
    first = options.neutral_first;
    last = options.neutral_last;
    if (first < 0 || last < first || last >= t.frames()) {
      throw InputError("neutral frames " + std::to_string(options.neutral_first) + "–" +
                       std::to_string(options.neutral_last) + ": expected FIRST-LAST with 0 ≤ FIRST ≤ LAST < " +
                       std::to_string(t.frames()) + " (the file's frames)");
    }
    if (last == first) throw InputError("neutral frames: give at least 2 frames");
    po.neutral_seconds = (last - first + 1) / t.rate_hz;
  }
  std::string status;
  int neutral_end = last;
  Pipeline p(&face, StereoRig::PaperDefault(), ColourPredicate::DefaultBlue(), TemplateForFace(face.face), po);
  Eigen::Matrix3Xd world;
  std::vector<bool> found;
  for (int f = first; f <= last; ++f) {
    FrameMarkers(t, external, f, &world, &found);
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
  prep.neutral = p.neutral();
  s.neutral_last = neutral_end;
  s.neutral_first = range ? first : std::max(0, neutral_end - prep.neutral.frames + 1);
  return prep;
}

std::unique_ptr<Pipeline> MakePipeline(const PreparedImport& prep) {
  auto p = std::make_unique<Pipeline>(&prep.face, StereoRig::PaperDefault(), ColourPredicate::DefaultBlue(),
                                      TemplateForFace(prep.face.face), prep.pipeline);
  p->SetNeutral(prep.neutral);
  return p;
}

// Every frame through `pipeline` (with `prep`'s neutral); `writer` (may be null) gets each
// record, and `s` (may be null) the gaps, the lost head frames and the per-marker residuals.
// Returns the IK's goals of the solved frames, for calibration, and their DOFs.
TakeGoals RunFrames(const MarkerTrajectories& t, const PreparedImport& prep, Pipeline* pipeline,
                    PerformanceWriter* writer, ImportSummary* s, std::vector<Eigen::VectorXd>* dofs) {
  TakeGoals take;
  Eigen::Matrix3Xd world;
  std::vector<bool> found;
  const std::vector<MarkerBinding>& bindings = pipeline->ik_solver().bindings();
  std::vector<std::vector<double>> residual_mm(bindings.size());
  for (int f = 0; f < t.frames(); ++f) {
    FrameMarkers(t, prep.external, f, &world, &found);
    const FrameRecord r = pipeline->ProcessMarkers(world, found, t.time_s[f]);
    if (s != nullptr) {
      for (bool ok : found) s->gaps_filled += !ok;
      s->head_frame_lost += r.outcome == FrameOutcome::kHeadFrameLost;
    }
    if (writer != nullptr) writer->Add(f, r);
    if (r.goals.cols() > 0) {
      take.goals.push_back(r.goals);
      take.valid.push_back(found);
      if (dofs != nullptr) dofs->push_back(r.dofs);
      if (s != nullptr) {
        const Eigen::Matrix3Xd solved = pipeline->ik_solver().MarkerPositions(r.dofs);
        for (std::size_t j = 0; j < bindings.size(); ++j) {
          if (!found[j] || !r.goals.col(j).allFinite()) continue;
          residual_mm[j].push_back((solved.col(j) - r.goals.col(j)).norm() * prep.face.face.mm_per_unit);
        }
      }
    }
  }
  if (s != nullptr) {
    s->marker_residuals.clear();
    for (std::size_t j = 0; j < bindings.size(); ++j) {
      if (residual_mm[j].empty()) continue;
      s->marker_residuals.push_back({bindings[j].name, Quantile(residual_mm[j], 0.5), Quantile(residual_mm[j], 0.95)});
    }
  }
  return take;
}

PerformerModel FitFromTake(const MarkerTrajectories& t, const std::string& source, const PreparedImport& prep,
                           const ImportOptions& options) {
  const std::unique_ptr<Pipeline> p = MakePipeline(prep);
  const TakeGoals take = RunFrames(t, prep, p.get(), nullptr, nullptr, nullptr);
  PerformerFitOptions fit = options.performer_fit;
  if (fit.presets == nullptr) fit.presets = &prep.face.presets;
  return FitPerformer(p->ik_solver(), take, prep.pipeline.ik, fit, source);
}

}  // namespace

PerformerModel CalibratePerformer(const MarkerTrajectories& t, const std::string& source, const MarkerMap& map,
                                  const ImportOptions& options, ImportSummary* summary) {
  const PreparedImport prep = Prepare(t, source, map, options);
  PerformerModel model = FitFromTake(t, source, prep, options);
  if (summary != nullptr) {
    *summary = prep.summary;
    summary->performer = "fitted from the take";
    summary->performer_model = model;
  }
  return model;
}

ImportSummary ImportTrajectories(const MarkerTrajectories& t, const std::string& source, const MarkerMap& map,
                                 const std::filesystem::path& out_dir, const ImportOptions& options) {
  const PreparedImport prep = Prepare(t, source, map, options);
  ImportSummary s = prep.summary;
  PerformerModel performer;
  if (!options.performer_file.empty()) {
    performer = PerformerModel::Load(options.performer_file);
    performer.CheckFor(prep.face.face, MakePipeline(prep)->ik_solver().bindings(), options.performer_file.string());
    s.performer = options.performer_file.string();
  } else if (options.calibrate) {
    // A take that cannot calibrate (too short, a marker never measured) is solved without a
    // performer, and the summary says why: the import goes through either way.
    try {
      performer = FitFromTake(t, source, prep, options);
      s.performer = "fitted from the take";
    } catch (const InputError& e) {
      s.performer = std::string("none (not calibrated: ") + e.what() + ")";
    }
  }
  s.performer_model = performer;

  // Every frame against the neutral, with the performer.
  const std::unique_ptr<Pipeline> pipeline = MakePipeline(prep);
  pipeline->SetPerformer(performer);
  PerformanceWriter writer(prep.face.face, pipeline->marker_template(), t.rate_hz);
  std::vector<Eigen::VectorXd> dofs;
  RunFrames(t, prep, pipeline.get(), &writer, &s, &dofs);
  s.pinned = CountPinned(prep.face.face, dofs);
  s.ik_residual_mm_median = Quantile(writer.ik_residuals_mm(), 0.5);
  s.ik_residual_mm_p95 = Quantile(writer.ik_residuals_mm(), 0.95);
  writer.Write(out_dir, *pipeline);
  if (!performer.empty() && options.performer_file.empty()) {
    performer.Save(out_dir / "performer.json", prep.face.face.mm_per_unit);
  }
  WriteFileAtomic(out_dir / "summary.json", s.ToJson().dump(2) + "\n");
  return s;
}

MarkerTrajectories LoadProcessedMarkers(const std::filesystem::path& dir) {
  const std::filesystem::path csv = dir / "markers.csv";
  if (!std::filesystem::is_directory(dir))
    throw InputError(dir.string() + ": not a folder (expected a process output or session folder)");
  if (!std::filesystem::exists(csv)) {
    throw InputError(dir.string() + ": no markers.csv; process the session first (facecap-cli process " + dir.string() +
                     " --out OUT) and export OUT");
  }
  return ReadWideCsv(csv);
}

}  // namespace facecap
