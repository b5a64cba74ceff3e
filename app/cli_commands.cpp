#include "cli_commands.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <numbers>
#include <optional>
#include <sstream>

#include <unistd.h>

#include "capture/session_metadata.h"
#include "capture/source_factory.h"
#include "ik/ik_solver.h"
#include "muscle/deformer.h"
#include "muscle/face_io.h"
#include "muscle/personalise.h"
#include "muscle/script.h"
#include "pipeline/offline.h"
#include "pipeline/pipeline.h"
#include "pipeline/soak.h"
#include "rbf/rbf.h"
#include "stream/live_link_face.h"
#include "stream/osc_streamer.h"
#include "synth/synth_session.h"
#include "tracking/blob_detector.h"
#include "tracking/calibration.h"
#include "tracking/marker_calibration.h"
#include "util/csv.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/json_util.h"

namespace facecap::cli {
namespace {

// Applies NAME=VALUE settings (jaw and gaze in radians, or with a 'deg' suffix) onto `dofs`.
void ApplySettings(const FaceModel& face, const std::vector<std::string>& settings, Eigen::VectorXd* dofs) {
  const std::vector<Dof> list = face.Dofs();
  for (const std::string& s : settings) {
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw InputError("--set " + s + ": expected NAME=VALUE");
    }
    const std::string name = s.substr(0, eq);
    std::string value = s.substr(eq + 1);
    const int index = face.DofIndex(name);
    if (index < 0) {
      std::string known;
      for (const Dof& d : list) known += (known.empty() ? "" : ", ") + d.name;
      throw InputError("--set " + s + ": face '" + face.name + "' has no DOF '" + name + "' (it has: " + known + ")");
    }
    double scale = 1.0;
    if (value.size() > 3 && value.substr(value.size() - 3) == "deg") {
      scale = std::numbers::pi / 180.0;
      value.resize(value.size() - 3);
    }
    double x = 0.0;
    if (ReadDouble(value, &x) != NumberText::kNumber) {
      throw InputError("--set " + s + ": '" + value + "' is not a number");
    }
    x *= scale;
    const Dof& d = list[index];
    if (x < d.min - 1e-12 || x > d.max + 1e-12) {
      throw InputError("--set " + s + ": " + std::to_string(x) + " is outside the bounds [" + std::to_string(d.min) +
                       ", " + std::to_string(d.max) + "] of " + name);
    }
    (*dofs)[index] = x;
  }
}

// The arguments of `process`.
struct ProcessArgs {
  std::string dir, out, face = "default", calib, templ, predicate, osc, osc_mapping, filter, performer, livelink;
  bool json = false, quiet = false, vmc = false, no_calibrate = false, no_align_views = false, estimate_offset = false,
       chroma_pairs = false, no_pose_filter = false;
  double offset_ms = 0.0, max_offset_s = 5.0, readout_ms = 0.0, osc_rate = 0.0;
  FilterOptions f;
  double anchor_outlier_mm = PipelineOptions().anchor_outlier_mm;
};

// The streams of a `process` run (off unless --osc / --livelink), with the face and map they send by.
struct ProcessStreams {
  std::unique_ptr<LoadedFace> osc_face;
  std::unique_ptr<BlendMap> osc_map;
  std::unique_ptr<OscStreamer> osc;
  std::unique_ptr<LiveLinkFaceSender> livelink;
};

// Declares `process`'s options into `a`.
// A command's SOURCE: a folder is a session, anything else a source spec (SourceSpec::Parse).
SourceSpec SourceOrSession(const std::string& text) {
  return SourceSpec::Parse(std::filesystem::is_directory(text) ? "session:" + text : text);
}

void DeclareProcessOptions(CLI::App* cmd, ProcessArgs* a) {
  cmd->add_option("SOURCE", a->dir,
                  "A session folder (or session:DIR), or videos:LEFT,RIGHT | images:LEFT_DIR,RIGHT_DIR with --calib")
      ->required();
  cmd->add_option("--out", a->out, "Output folder")->required();
  cmd->add_option("--face", a->face,
                  std::string(kFaceHelp) + " (default: the face a synthetic session was rendered with, else default)")
      ->capture_default_str();
  cmd->add_option("--calib", a->calib, "Calibration (default: the session's; needed for videos and images)");
  cmd->add_option("--template", a->templ, "Marker template (default: the face's markers)");
  cmd->add_option("--performer", a->performer,
                  "performer.json from calibrate-performer (default: fit the performer from this session)");
  cmd->add_flag("--no-calibrate", a->no_calibrate,
                "Solve with the face's own marker model (no performer fitted from the session)");
  cmd->add_option("--predicate", a->predicate, "Colour predicate (default: blue stickers)");
  cmd->add_flag("--json", a->json, "Print the summary as JSON");
  cmd->add_flag("--quiet", a->quiet, "No progress bar");
  cmd->add_option(
         "--filter", a->filter,
         "Temporal filter of the 3-D markers: imm (still/moving Kalman), one-euro, mean (the paper's), none; default " +
             std::string(FilterKindName(FilterOptions{}.kind)))
      ->check(CLI::IsMember({"imm", "one-euro", "mean", "none"}));
  cmd->add_option("--filter-min-cutoff", a->f.min_cutoff_hz, "One-Euro cutoff at rest, Hz")->capture_default_str();
  cmd->add_option("--filter-beta", a->f.beta, "One-Euro cutoff growth with speed, Hz per mm/s")->capture_default_str();
  cmd->add_option("--filter-speed-cutoff", a->f.derivative_cutoff_hz, "One-Euro cutoff of the speed estimate, Hz")
      ->capture_default_str();
  cmd->add_option("--filter-window", a->f.window, "Moving-average frames (--filter mean)")->capture_default_str();
  cmd->add_option("--filter-process-noise", a->f.process_noise,
                  "IMM moving model's acceleration noise, mm²/s³ (higher follows faster, smooths less)")
      ->capture_default_str();
  cmd->add_option("--filter-noise-scale", a->f.noise_scale, "IMM: each marker's σ is its neutral spread times this")
      ->capture_default_str();
  cmd->add_option("--filter-outlier-gate", a->f.outlier_gate,
                  "IMM: a sample this surprising (normalised innovation squared) or more counts for less")
      ->capture_default_str();
  cmd->add_option("--filter-still-noise", a->f.still_noise, "IMM still model's drift, mm²/s")->capture_default_str();
  cmd->add_option("--filter-switch-rate", a->f.switch_rate_hz, "IMM changes between still and moving per second")
      ->capture_default_str();
  cmd->add_option("--filter-noise", a->f.measurement_noise_mm,
                  "IMM per-axis marker noise, mm, where the neutral capture measured none")
      ->capture_default_str();
  cmd->add_option("--anchor-outlier", a->anchor_outlier_mm,
                  "Leave out of the head frame an anchor this far (mm) from where the others put it; 0 keeps all")
      ->capture_default_str();
  cmd->add_option("--offset-ms", a->offset_ms,
                  "Two videos started at different moments: the right one started this many ms after the left")
      ->capture_default_str();
  cmd->add_flag("--estimate-offset", a->estimate_offset,
                "Two videos: estimate the offset between them from the markers' motion (the performer must move "
                "the head) and use it");
  cmd->add_option("--max-offset-s", a->max_offset_s, "With --estimate-offset: search this far either way, s")
      ->capture_default_str();
  cmd->add_option("--rolling-shutter-ms", a->readout_ms,
                  "The cameras' rolling shutter: rows read out over this time, first to last (0: global shutter)")
      ->capture_default_str();
  cmd->add_flag("--no-align-views", a->no_align_views,
                "Triangulate the two images of a pair as they are (default: bring the right view to the left "
                "camera's instant from the frames' timestamps, for unsynchronised cameras)");
  cmd->add_flag("--decoded-chroma-pairs", a->chroma_pairs,
                "Frames decoded from JPEG or video (BGR): place the stickers by each pixel pair's chroma as for "
                "a YUYV camera (default: by luma inside the chroma's footprint, as their chroma is 4:2:0)");
  cmd->add_flag("--no-head-pose-filter", a->no_pose_filter,
                "Place the world markers by each frame's own head pose (default: by the filtered pose)");
  cmd->add_option("--osc", a->osc, "Stream each solved frame's DOFs and head pose over OSC to HOST:PORT");
  cmd->add_flag("--vmc", a->vmc, "With --osc: also send VMC blendshapes, head and eye bones");
  cmd->add_option("--osc-mapping", a->osc_mapping, "With --vmc: DOF -> blendshape map (JSON)");
  cmd->add_option("--osc-rate", a->osc_rate,
                  "With --osc or --livelink: at most this many frames per second (0: every frame)");
  cmd->add_option("--livelink", a->livelink,
                  "Stream each solved frame to Unreal's Live Link Face source at HOST[:PORT] (port 11111 by default)");
}

// The tracker's view alignment, rolling shutter and chroma, and the two videos' offset.
void SetProcessTracking(const ProcessArgs& a, ProcessOptions* o) {
  o->pipeline.tracker.align_views = !a.no_align_views;
  o->pipeline.filter_head_pose = !a.no_pose_filter;
  o->pipeline.tracker.readout_ms = a.readout_ms;
  if (a.chroma_pairs) o->pipeline.tracker.decoded_chroma = ChromaSampling::kHalfHorizontal;
  if (a.estimate_offset && a.offset_ms != 0.0) throw InputError("--offset-ms and --estimate-offset: give one");
  o->right_offset_ms = a.offset_ms;
  o->estimate_offset = a.estimate_offset;
  o->max_offset_s = a.max_offset_s;
}

// Opens the OSC and Live Link streams asked for; throws InputError for a stream option without its stream.
void OpenProcessStreams(const ProcessArgs& a, ProcessStreams* st) {
  if (!a.osc.empty()) {
    OscStreamOptions so;
    so.to = ParseOscDestination(a.osc);
    so.vmc = a.vmc;
    so.max_rate_hz = a.osc_rate;
    st->osc_face = std::make_unique<LoadedFace>(LoadFace(a.face));
    if (a.vmc) {
      st->osc_map = std::make_unique<BlendMap>(
          LoadBlendMap(a.osc_mapping.empty() ? DefaultBlendMapPath() : std::filesystem::path(a.osc_mapping)));
    }
    st->osc = std::make_unique<OscStreamer>(&st->osc_face->face, so, st->osc_map.get());
  } else if (a.vmc || (!a.osc_mapping.empty() && a.livelink.empty()) || (a.osc_rate != 0.0 && a.livelink.empty())) {
    throw InputError("process: --vmc, --osc-mapping and --osc-rate need --osc HOST:PORT (or --livelink)");
  }
  if (!a.livelink.empty()) {
    LiveLinkFaceOptions lo;
    lo.to = ParseLiveLinkDestination(a.livelink);
    lo.max_rate_hz = a.osc_rate;
    // Frame numbers at the take's own rate: a session's, or the source's.
    const SourceSpec spec = SourceOrSession(a.dir);
    const double fps = spec.kind == SourceSpec::Kind::kSession ? ReadSessionMetadata(spec.left).fps
                                                               : OpenStereoSource(spec)->Info().fps;
    if (fps >= 1.0 && fps <= 1000.0) lo.fps = fps;
    if (!st->osc_face) st->osc_face = std::make_unique<LoadedFace>(LoadFace(a.face));
    st->livelink = std::make_unique<LiveLinkFaceSender>(
        &st->osc_face->face, lo,
        LoadBlendMap(a.osc_mapping.empty() ? DefaultBlendMapPath() : std::filesystem::path(a.osc_mapping)));
  }
}

// The marker filter, the anchor outlier test, the input files, the performer and the progress bar.
void SetProcessFilterAndInputs(ProcessArgs& a, ProcessOptions* o) {
  if (!a.filter.empty()) {
    a.f.kind = ParseFilterKind(a.filter);
  }
  o->pipeline.filter.kind = a.f.kind;
  o->pipeline.filter.min_cutoff_hz = a.f.min_cutoff_hz;
  o->pipeline.filter.beta = a.f.beta;
  o->pipeline.filter.derivative_cutoff_hz = a.f.derivative_cutoff_hz;
  o->pipeline.filter.window = a.f.window;
  o->pipeline.filter.process_noise = a.f.process_noise;
  o->pipeline.filter.still_noise = a.f.still_noise;
  o->pipeline.filter.noise_scale = a.f.noise_scale;
  o->pipeline.filter.outlier_gate = a.f.outlier_gate;
  o->pipeline.filter.switch_rate_hz = a.f.switch_rate_hz;
  o->pipeline.filter.measurement_noise_mm = a.f.measurement_noise_mm;
  o->pipeline.anchor_outlier_mm = a.anchor_outlier_mm;
  o->pipeline.filter.Validate();
  o->face = a.face;
  o->calibration = a.calib;
  o->marker_template = a.templ;
  o->predicate = a.predicate;
  if (!a.performer.empty() && a.no_calibrate) throw InputError("--performer and --no-calibrate: give one");
  o->performer_file = a.performer;
  o->calibrate = !a.no_calibrate;
  if (!a.quiet) {
    o->progress = [](std::size_t done, std::size_t total) {
      if (done % 10 != 0 && done != total) return;
      const int width = 40;
      const int filled = total ? static_cast<int>(width * done / total) : width;
      std::cerr << "\r[" << std::string(filled, '#') << std::string(width - filled, ' ') << "] " << done << "/" << total
                << (done == total ? "\n" : "") << std::flush;
    };
  }
}

// A synthetic session is solved with the face it was rendered with unless --face says otherwise:
// its truth (the DOFs, the presets its apexes hold) is that face's.
void ResolveProcessFace(bool face_given, ProcessArgs* a) {
  const SourceSpec spec = SourceOrSession(a->dir);
  if (spec.kind != SourceSpec::Kind::kSession) return;
  const std::string made_with = SyntheticSessionFace(spec.left);
  if (made_with.empty() || made_with == a->face) return;
  if (face_given) {
    std::cerr << "process: the session was rendered with the face '" << made_with << "' and is solved with '" << a->face
              << "': its scores against the truth compare two faces\n";
    return;
  }
  // Loaded once, by the processing itself: a face that is not found here is named by its error.
  std::cerr << "process: solving with the face the session was rendered with, '" << made_with
            << "' (--face to choose another)\n";
  a->face = made_with;
}

// Runs `process` and prints its notices, the streams' summaries and the summary.
void RunProcess(const ProcessArgs& a, const ProcessOptions& o, const ProcessStreams& st) {
  std::vector<std::string> notices;
  const ProcessSummary s = ProcessSource(a.dir, a.out, o, &notices);
  for (const std::string& n : notices) std::cerr << "process: " << n << "\n";
  if (st.osc) std::cerr << "OSC stream to " << a.osc << ": " << st.osc->summary().Report() << "\n";
  if (st.livelink) std::cerr << "Live Link to " << a.livelink << ": " << st.livelink->summary().Report() << "\n";
  if (a.json) {
    std::cout << s.ToJson().dump(2) << "\n";
  } else {
    std::cout << s.ToJson().dump() << "\nwrote " << a.out << "/{markers.csv,dofs.csv,script.fcs,expression.csv}\n";
  }
}

}  // namespace

void AddInfoCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("info", "Describe a face: mesh size, eyes, DOFs and markers");
  auto face_spec = std::make_shared<std::string>("default");
  auto json = std::make_shared<bool>(false);
  cmd->add_option("--face", *face_spec, kFaceHelp)->capture_default_str();
  cmd->add_flag("--json", *json, "Print JSON");
  cmd->callback([face_spec, json]() {
    const LoadedFace loaded = LoadFace(*face_spec);
    const FaceModel& face = loaded.face;
    Json out;
    out["name"] = face.name;
    out["units"] = face.units;
    out["mm_per_unit"] = face.mm_per_unit;
    out["vertices"] = face.VertexCount();
    out["triangles"] = face.TriangleCount();
    out["eyes"] = face.rig.eyes.size();
    out["dofs"] = Json::array();
    for (const Dof& d : face.Dofs()) {
      out["dofs"].push_back(
          {{"name", d.name}, {"type", std::string(DofTypeName(d.type))}, {"min", d.min}, {"max", d.max}});
    }
    // Each marker with the vertex its sticker sits on, its role and where the neutral face has
    // it (mm, model axes); each preset with its DOF values.
    out["markers"] = Json::array();
    for (const MarkerSpec& m : face.rig.markers) {
      const Eigen::Vector3d p = face.neutral.col(m.vertex) * face.mm_per_unit;
      out["markers"].push_back({{"name", m.name},
                                {"vertex", m.vertex},
                                {"role", m.role == MarkerRole::kAnchor ? "anchor" : "expression"},
                                {"neutral_mm", {p.x(), p.y(), p.z()}}});
    }
    out["presets"] = Json::array();
    const std::vector<std::string> dof_names = face.DofNames();
    for (size_t p = 0; p < loaded.presets.names.size(); ++p) {
      Json values = Json::object();
      for (size_t k = 0; k < dof_names.size(); ++k) {
        values[dof_names[k]] = loaded.presets.dofs[p][static_cast<Eigen::Index>(k)];
      }
      out["presets"].push_back({{"name", loaded.presets.names[p]}, {"dofs", values}});
    }
    // What the face's markers can tell apart (IkSolver::Analyse at the neutral face).
    Json observability = Json::object();
    if (!face.rig.markers.empty()) {
      const FaceDeformer deformer(&face);
      const IkSolver solver(&deformer, BindMarkers(deformer, face.rig.markers));
      const Observability obs = solver.Analyse(face.NeutralDofs());
      const std::vector<std::string> names = face.DofNames();
      observability["rank"] = obs.rank;
      observability["unobserved"] = Json::array();
      for (int k : obs.unobserved) observability["unobserved"].push_back(names[k]);
      observability["alike"] = Json::array();
      for (const Observability::AlikePair& p : obs.alike) {
        observability["alike"].push_back({{"dofs", {names[p.a], names[p.b]}}, {"cosine", p.cosine}});
      }
    }
    out["observability"] = observability;
    if (*json) {
      std::cout << out.dump(2) << "\n";
      return;
    }
    std::cout << "face " << face.name << " (" << face.units << ", " << face.mm_per_unit
              << " mm/unit): " << face.VertexCount() << " vertices, " << face.TriangleCount() << " triangles, "
              << face.rig.eyes.size() << " eyes\n";
    std::cout << face.DofCount() << " DOFs:\n";
    for (const Dof& d : face.Dofs()) {
      std::cout << "  " << d.name << " (" << DofTypeName(d.type) << ") [" << d.min << ", " << d.max << "]\n";
    }
    std::cout << face.rig.markers.size() << " markers:";
    for (const MarkerSpec& m : face.rig.markers) std::cout << ' ' << m.name;
    std::cout << "\npresets:";
    for (const std::string& p : loaded.presets.names) std::cout << ' ' << p;
    std::cout << "\n";
    if (!observability.empty()) {
      std::cout << "the markers see " << observability["rank"].get<int>() << " independent motions of the "
                << face.DofCount() << " DOFs at the neutral face";
      if (!observability["unobserved"].empty()) {
        std::cout << "; no marker moves with";
        for (const Json& n : observability["unobserved"]) std::cout << ' ' << n.get<std::string>();
      }
      std::cout << "\n";
      if (!observability["alike"].empty())
        std::cout << "the markers can hardly tell apart (cosine of their motions):\n";
      for (const Json& p : observability["alike"]) {
        std::cout << "  " << p["dofs"][0].get<std::string>() << " ~ " << p["dofs"][1].get<std::string>() << " ("
                  << p["cosine"].get<double>() << ")\n";
      }
    }
  });
}

void AddDeformCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("deform", "Write the face deformed by DOF settings, an expression or a script as OBJ");
  struct Args {
    std::string face = "default";
    std::vector<std::string> set;
    std::string expression;
    std::string script;
    double time = 0.0;
    bool time_given = false;
    std::string out;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--face", a->face, kFaceHelp)->capture_default_str();
  cmd->add_option("--set", a->set, "NAME=VALUE (jaw/gaze in radians, or e.g. jaw=12deg); repeatable");
  cmd->add_option("--expression", a->expression, "Start from this preset (e.g. happiness)");
  cmd->add_option("--script", a->script, "Muscle-parameter script (.fcs) to sample");
  auto* time_opt = cmd->add_option("--time", a->time, "Time in seconds at which to sample --script");
  cmd->add_option("--out", a->out, "Output OBJ (the face's own vertex order)")->required();
  cmd->callback([a, time_opt]() {
    const LoadedFace loaded = LoadFace(a->face);
    const FaceModel& face = loaded.face;
    Eigen::VectorXd dofs = face.NeutralDofs();
    if (!a->expression.empty()) {
      const int p = loaded.presets.Index(a->expression);
      if (p < 0) {
        std::string known;
        for (const auto& n : loaded.presets.names) known += (known.empty() ? "" : ", ") + n;
        throw InputError("--expression " + a->expression + ": face '" + face.name +
                         "' has no such preset (it has: " + known + ")");
      }
      dofs = loaded.presets.dofs[p];
    }
    if (!a->script.empty()) {
      const Script script = LoadScript(a->script);
      const std::vector<int> map = MapScriptDofs(script, face.DofNames());
      const Eigen::VectorXd s = SampleFaceDofs(script, map, face.DofCount(), a->time);
      for (size_t i = 0; i < map.size(); ++i) dofs[map[i]] = s[map[i]];
    } else if (time_opt->count() > 0) {
      throw InputError("--time needs --script");
    }
    ApplySettings(face, a->set, &dofs);
    FaceDeformer deformer(&face);
    Eigen::Matrix3Xd positions;
    deformer.Deform(dofs, &positions);
    SaveDeformedObj(face, positions, a->out);
    std::cerr << "wrote " << a->out << " (" << face.VertexCount() << " vertices)\n";
  });
}

void AddRbfCommands(CLI::App& app) {
  auto* rbf = app.add_subcommand("rbf", "Fit and evaluate biharmonic RBF maps (method.md §7)");
  rbf->require_subcommand(1);
  auto* fit = rbf->add_subcommand("fit", "Fit a map from centres to values (CSV x,y,z rows)");
  struct FitArgs {
    std::string centres, values, out;
    double lambda = 0.0;
  };
  auto f = std::make_shared<FitArgs>();
  fit->add_option("--centers,--centres", f->centres, "CSV of centres")->required();
  fit->add_option("--values", f->values, "CSV of values, one row per centre")->required();
  fit->add_option("--lambda", f->lambda, "Smoothing (0 interpolates exactly)")->capture_default_str();
  fit->add_option("--out", f->out, "Coefficient file (JSON, facecap.rbf)")->required();
  fit->callback([f]() {
    const NamedPoints c = ReadPointsCsv(f->centres);
    const NamedPoints v = ReadPointsCsv(f->values);
    if (c.points.cols() != v.points.cols()) {
      throw InputError(f->values + ": " + std::to_string(v.points.cols()) + " values for " +
                       std::to_string(c.points.cols()) + " centres in " + f->centres);
    }
    RbfOptions options;
    options.lambda = f->lambda;
    RbfFitSummary summary;
    RbfFile file;
    file.map = RbfMap::Fit(c.points, v.points, options, &summary);
    SaveRbf(file, f->out);
    std::cout << summary.BriefReport() << "\n";
  });
  auto* eval = rbf->add_subcommand("eval", "Evaluate a fitted map at points (CSV x,y,z rows)");
  struct EvalArgs {
    std::string coeffs, points, out;
  };
  auto e = std::make_shared<EvalArgs>();
  eval->add_option("--coeffs", e->coeffs, "Coefficient file from `rbf fit`")->required();
  eval->add_option("--points", e->points, "CSV of points")->required();
  eval->add_option("--out", e->out, "Output CSV")->required();
  eval->callback([e]() {
    const RbfFile file = LoadRbf(e->coeffs);
    if (file.map.dimensions() != 3) {
      throw InputError(e->coeffs + ": the map has " + std::to_string(file.map.dimensions()) +
                       " outputs; `rbf eval` writes x,y,z");
    }
    const NamedPoints p = ReadPointsCsv(e->points);
    WritePointsCsv(file.map.Evaluate(p.points), e->out);
    std::cerr << "wrote " << p.points.cols() << " points to " << e->out << "\n";
  });
}

void AddPersonaliseCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("personalise", "Map a face onto a subject's 3-D landmarks (CSV name,x,y,z in mm)");
  struct Args {
    std::string face = "default", landmarks, out;
    double lambda = 0.0;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--face", a->face, kFaceHelp)->capture_default_str();
  cmd->add_option("--landmarks", a->landmarks,
                  "CSV rows name,x,y,z: a landmark or marker name of the face and its position on "
                  "the subject (mm)")
      ->required();
  cmd->add_option("--lambda", a->lambda, "RBF smoothing")->capture_default_str();
  cmd->add_option("--out", a->out, "Output folder for the personalised face asset")->required();
  cmd->callback([a]() {
    const LoadedFace loaded = LoadFace(a->face);
    const NamedPoints lm = ReadPointsCsv(a->landmarks, true);
    for (size_t i = 0; i < lm.names.size(); ++i) {
      if (lm.names[i].empty()) {
        throw InputError(a->landmarks + ": row " + std::to_string(i + 1) +
                         " has no name; personalise needs name,x,y,z rows");
      }
    }
    const std::vector<int> vertices = ResolveLandmarkNames(loaded.face, lm.names);
    RbfOptions options;
    options.lambda = a->lambda;
    PersonaliseSummary summary;
    FaceModel face = PersonaliseFace(loaded.face, vertices, lm.points, "mm", 1.0, options, &summary);
    face.name = loaded.face.name + "-personalised";
    // Contractions that are lengths (paper profile, ellipsoids) scale with the face, as their
    // bounds did: scale the presets by the same per-muscle factor.
    ExpressionPresets presets = loaded.presets;
    for (auto& d : presets.dofs) {
      for (size_t m = 0; m < face.rig.muscles.size(); ++m) {
        const double old_max = loaded.face.rig.muscles[m].max;
        if (old_max != 0.0) d[static_cast<Eigen::Index>(m)] *= face.rig.muscles[m].max / old_max;
      }
      d = face.ClampDofs(d);
    }
    SaveFaceAsset(face, presets, a->out);
    std::cout << summary.BriefReport() << "\nwrote " << a->out << "/face.json\n";
  });
}

void AddCalibrateCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("calibrate", "Stereo calibration from chessboard or circle-grid image pairs");
  struct Args {
    std::string left, right, board = "9x6", out;
    double square = 25.0;
    bool circles = false, json = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--left", a->left, "Glob of the left images (quote it)")->required();
  cmd->add_option("--right", a->right, "Glob of the right images (same count, same order)")->required();
  cmd->add_option("--board", a->board, "Inner corners (or circles) COLSxROWS")->capture_default_str();
  cmd->add_option("--square", a->square, "Square (or circle) spacing in mm")->capture_default_str();
  cmd->add_flag("--circles", a->circles, "A symmetric circle grid instead of a chessboard");
  cmd->add_option("--out", a->out, "Calibration file (OpenCV YAML)")->required();
  cmd->add_flag("--json", a->json, "Print the summary as JSON");
  cmd->callback([a]() {
    CalibrationOptions o;
    const auto x = a->board.find('x');
    if (x == std::string::npos || !ParseInt(a->board.substr(0, x), &o.columns) ||
        !ParseInt(a->board.substr(x + 1), &o.rows)) {
      throw InputError("--board " + a->board + ": expected COLSxROWS, e.g. 9x6");
    }
    o.square_mm = a->square;
    o.pattern = a->circles ? CalibrationPattern::kCircleGrid : CalibrationPattern::kChessboard;
    CalibrationSummary s;
    const StereoRig rig = CalibrateStereo(MatchCalibrationImages(a->left, a->right), o, &s);
    rig.Save(a->out);
    if (a->json) {
      Json out = {{"pairs_used", s.pairs_used},
                  {"rms_px", s.rms_px},
                  {"epipolar_error_px", s.epipolar_error_px},
                  {"baseline_mm", s.baseline_mm}};
      Json rejected = Json::array();
      for (const CalibrationView& v : s.views) {
        if (!v.used) rejected.push_back({{"left", v.left_name}, {"right", v.right_name}, {"why", v.note}});
      }
      out["rejected"] = rejected;
      std::cout << out.dump(2) << "\n";
    } else {
      std::cout << s.BriefReport() << "\nwrote " << a->out << "\n";
    }
  });
}

void AddCalibrateMarkersCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "calibrate-markers",
      "The rig's pose between the cameras from the stickers of a take with head motion, without a board "
      "(docs/method.md \"Calibration from the stickers\")");
  struct Args {
    std::string source, out, intrinsics, predicate, templ, face = "default", sticker, compare;
    double focal_px = 0.0, baseline_mm = 0.0, seconds = 20.0;
    bool json = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("SOURCE", a->source, "A session folder, videos:LEFT,RIGHT or images:LEFT_DIR,RIGHT_DIR")->required();
  cmd->add_option("--out", a->out, "Calibration file to write (OpenCV YAML, as `calibrate` writes)")->required();
  auto* intr = cmd->add_option("--intrinsics", a->intrinsics,
                               "A calibration file whose two cameras' intrinsics (K, distortion) are kept");
  auto* focal = cmd->add_option("--focal-px", a->focal_px,
                                "Or the focal length in pixels of both cameras (principal point at the image "
                                "centre, no distortion)");
  intr->excludes(focal);
  auto* base = cmd->add_option("--baseline-mm", a->baseline_mm, "The scale: the distance between the lenses, mm");
  auto* stick = cmd->add_option("--sticker-distance", a->sticker,
                                "Or the distance between two stickers measured on "
                                "the face: NAME,NAME,MM (e.g. left_outer_eye,right_outer_eye,95)");
  base->excludes(stick);
  cmd->add_option("--seconds", a->seconds, "Use the take's first seconds")->capture_default_str();
  cmd->add_option("--predicate", a->predicate, "Colour predicate (JSON, from the GUI's brush); default blue");
  cmd->add_option("--template", a->templ, "Marker template (names the stickers); default: the face's");
  cmd->add_option("--face", a->face, kFaceHelp)->capture_default_str();
  cmd->add_option("--compare", a->compare, "A reference calibration (a chessboard's) to report the difference from");
  cmd->add_flag("--json", a->json, "Print the summary as JSON");
  cmd->callback([a]() {
    if (a->intrinsics.empty() && !(a->focal_px > 0.0)) {
      throw InputError(
          "calibrate-markers: give the cameras' intrinsics with --intrinsics FILE (a chessboard "
          "calibration) or --focal-px F");
    }
    MarkerCalibrationOptions o;
    o.baseline_mm = a->baseline_mm;
    if (!a->sticker.empty()) {
      const auto c1 = a->sticker.find(','), c2 = a->sticker.rfind(',');
      if (c1 == std::string::npos || c2 == c1 ||
          ReadDouble(a->sticker.substr(c2 + 1), &o.sticker_distance_mm) != NumberText::kNumber) {
        throw InputError("--sticker-distance " + a->sticker +
                         ": expected NAME,NAME,MM (e.g. left_outer_eye,"
                         "right_outer_eye,95)");
      }
      o.sticker_a = a->sticker.substr(0, c1);
      o.sticker_b = a->sticker.substr(c1 + 1, c2 - c1 - 1);
    }
    if (!(a->seconds > 0.0)) throw InputError("--seconds must be > 0");
    o.Validate();
    const SourceSpec spec = SourceOrSession(a->source);
    if (spec.kind == SourceSpec::Kind::kV4l2 || spec.kind == SourceSpec::Kind::kDc1394) {
      throw InputError(a->source + ": record the take first (facecap-cli record " + a->source +
                       " --out SESSION --seconds 20), then calibrate from the session");
    }
    const ColourPredicate predicate =
        a->predicate.empty() ? ColourPredicate::DefaultBlue() : ColourPredicate::Load(a->predicate);
    const MarkerTemplate templ =
        a->templ.empty() ? TemplateForFace(LoadFace(a->face).face) : MarkerTemplate::Load(a->templ);
    const BlobDetector detector(&predicate);
    std::vector<StereoBlobs> frames;
    Image scratch;
    int width = 0, height = 0;
    {
      std::unique_ptr<StereoSource> source = OpenStereoSource(spec);
      source->Start();
      const double fps = source->Info().fps > 0.0 ? source->Info().fps : 30.0;
      const auto max_frames = static_cast<size_t>(std::ceil(a->seconds * fps));
      while (!source->AtEnd() && frames.size() < max_frames) {
        const std::optional<StereoFrame> f = source->Next(std::chrono::milliseconds(5000));
        if (!f) continue;
        width = f->left.image.width;
        height = f->left.image.height;
        StereoBlobs b;
        // Decoded frames by each pixel pair's chroma, not by luma as the tracker: over a take the
        // noise averages out, while luma's bias on the lip and chin stickers (the dark lines
        // beside them) would turn the rig (docs/method.md "Calibration from the stickers").
        for (const Blob& blob : DetectAsTracked(detector, f->left.image, &scratch, ChromaSampling::kHalfHorizontal)) {
          b.left.emplace_back(blob.x, blob.y);
        }
        for (const Blob& blob : DetectAsTracked(detector, f->right.image, &scratch, ChromaSampling::kHalfHorizontal)) {
          b.right.emplace_back(blob.x, blob.y);
        }
        frames.push_back(std::move(b));
      }
    }
    if (frames.empty()) throw InputError(a->source + ": no frames to calibrate from");
    CameraIntrinsics left, right;
    if (!a->intrinsics.empty()) {
      const StereoRig given = StereoRig::Load(a->intrinsics);
      left = given.left;
      right = given.right;
      if (left.width != width || left.height != height) {
        throw InputError(a->intrinsics + ": made for " + std::to_string(left.width) + "x" +
                         std::to_string(left.height) + " images, but " + a->source + " has " + std::to_string(width) +
                         "x" + std::to_string(height));
      }
    } else {
      left.width = width;
      left.height = height;
      left.k << a->focal_px, 0, 0.5 * width - 0.5, 0, a->focal_px, 0.5 * height - 0.5, 0, 0,
          1;  // OpenCV's pixel centres
      right = left;
    }
    MarkerCalibrationSummary s;
    const StereoRig rig = CalibrateRigFromMarkers(frames, left, right, templ, o, &s);
    rig.Save(a->out);
    Json out = {{"frames", s.frames},
                {"frames_matched", s.frames_matched},
                {"matches", s.correspondences},
                {"inliers", s.inliers},
                {"epipolar_rms_px", s.epipolar_rms_px},
                {"epipolar_median_px", s.epipolar_median_px},
                {"baseline_mm", s.baseline_mm},
                {"scale_from", s.scale_from},
                {"homography_fraction", s.homography_fraction}};
    std::string compared;
    if (!a->compare.empty()) {
      const StereoRig ref = StereoRig::Load(a->compare);
      const double rotation_deg = Eigen::AngleAxisd(rig.r * ref.r.transpose()).angle() * 180.0 / std::numbers::pi;
      const double direction_deg =
          std::acos(std::clamp(rig.t.normalized().dot(ref.t.normalized()), -1.0, 1.0)) * 180.0 / std::numbers::pi;
      const double baseline_pct = 100.0 * (rig.baseline_mm() / ref.baseline_mm() - 1.0);
      out["compared_with"] = {{"file", a->compare},
                              {"rotation_deg", rotation_deg},
                              {"baseline_direction_deg", direction_deg},
                              {"baseline_error_percent", baseline_pct}};
      std::ostringstream c;
      c.precision(3);
      c << "\nagainst " << a->compare << ": rotation " << rotation_deg << " deg, baseline direction " << direction_deg
        << " deg, baseline " << (baseline_pct >= 0 ? "+" : "") << baseline_pct << " %";
      compared = c.str();
    }
    if (a->json) {
      std::cout << out.dump(2) << "\n";
    } else {
      std::cout << s.BriefReport() << compared << "\nwrote " << a->out << "\n";
    }
  });
}

void AddProcessCommand(CLI::App& app) {
  auto* cmd =
      app.add_subcommand("process", "Track a recorded session, two videos or two image folders and solve their DOFs");
  auto a = std::make_shared<ProcessArgs>();
  DeclareProcessOptions(cmd, a.get());
  cmd->callback([a, cmd]() {
    ResolveProcessFace(cmd->count("--face") > 0, a.get());
    ProcessOptions o;
    SetProcessTracking(*a, &o);
    // The stream (off unless --osc) checks its destination and map before any work is done.
    ProcessStreams streams;
    OpenProcessStreams(*a, &streams);
    if (streams.osc || streams.livelink) {
      o.on_dofs = [&osc = streams.osc, &livelink = streams.livelink](double t, const Eigen::VectorXd& dofs,
                                                                     const Eigen::Isometry3d& world_from_head) {
        if (osc) osc->SendFrame(t, dofs, &world_from_head);
        if (livelink) livelink->SendFrame(t, dofs, &world_from_head);
      };
    }
    SetProcessFilterAndInputs(*a, &o);
    RunProcess(*a, o, streams);
  });
}

void AddSoakCommand(CLI::App& app) {
  auto* cmd =
      app.add_subcommand("soak",
                         "Run the synthetic performer live (default 60 frames/s) through the whole pipeline for a long "
                         "time; report frames processed and dropped, latency and memory per interval and overall");
  struct Args {
    SoakOptions o;
    double minutes = 30.0;
    std::string out;
    bool json = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--minutes", a->minutes, "Measured time, minutes")->capture_default_str();
  cmd->add_option("--fps", a->o.fps, "Frame rate of the performer")->capture_default_str();
  cmd->add_option("--face", a->o.face, kFaceHelp)->capture_default_str();
  cmd->add_option("--warmup", a->o.warmup_s, "Seconds not counted at the start")->capture_default_str();
  cmd->add_option("--interval", a->o.sample_every_s, "Seconds per progress sample")->capture_default_str();
  cmd->add_option("--noise", a->o.noise_sigma, "Sensor noise, grey levels")->capture_default_str();
  cmd->add_option("--seed", a->o.seed, "Random seed")->capture_default_str();
  cmd->add_option("--out", a->out, "Also write the JSON report to this file");
  cmd->add_flag("--json", a->json, "Print the report as JSON");
  cmd->callback([a]() {
    a->o.seconds = a->minutes * 60.0;
    a->o.Check();
    if (!a->out.empty()) {  // fail now, not after half an hour
      const std::filesystem::path dir = std::filesystem::path(a->out).parent_path();
      const std::filesystem::path where = dir.empty() ? "." : dir;
      if (!std::filesystem::is_directory(where) || ::access(where.c_str(), W_OK) != 0) {
        throw InputError("soak: cannot write the report into " + where.string() +
                         " (no such folder, or no permission); give --out a writable path");
      }
    }
    std::cerr << "soak: " << a->o.seconds << " s at " << a->o.fps << " frames/s after " << a->o.warmup_s
              << " s of warm-up\n";
    const SoakReport r = RunSoak(a->o, [](const SoakSample& s) {
      std::cerr << "soak: t = " << std::lround(s.t_s) << " s: " << s.processed << " processed, " << s.dropped
                << " dropped, tracked " << s.tracked_fraction << ", latency p50 " << s.latency_ms_p50 << " / p99 "
                << s.latency_ms_p99 << " ms, RSS " << s.rss_kb / 1024 << " MiB\n";
    });
    const std::string text = r.ToJson().dump(2) + "\n";
    if (!a->out.empty()) WriteFileAtomic(a->out, text);
    for (const std::string& n : r.notices) std::cerr << "soak: " << n << "\n";
    if (a->json) {
      std::cout << text;
    } else {
      std::cout << r.frames_processed << " frames processed, " << r.frames_dropped << " dropped in " << r.elapsed_s
                << " s; latency p50 " << r.latency_ms_p50 << " ms, p99 " << r.latency_ms_p99 << " ms; RSS "
                << r.rss_kb_start / 1024 << " -> " << r.rss_kb_end / 1024 << " MiB\n";
    }
  });
}

}  // namespace facecap::cli
