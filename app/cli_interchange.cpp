#include "cli_interchange.h"

#include "cli_gltf.h"

#include <filesystem>
#include <functional>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "interchange/c3d.h"
#include "interchange/marker_trajectories.h"
#include "interchange/trc.h"
#include "interchange/wide_csv.h"
#include "pipeline/import.h"
#include "util/csv.h"
#include "util/error.h"
#include "util/json_util.h"

namespace facecap::cli {

namespace {

// The options `import` and `calibrate-performer` share: which trajectories, how to read them,
// which face and where its neutral is.
struct TrajectoryArgs {
  std::string file, map, face = "default", units, neutral;
  double fps = 0.0;
};

void AddTrajectoryOptions(CLI::App* cmd, TrajectoryArgs* a) {
  cmd->add_option("FILE", a->file,
                  "Trajectories: .c3d, .trc or .csv (time, NAME_x, NAME_y, NAME_z, …), or a processed session folder")
      ->required();
  cmd->add_option("--markers", a->map,
                  "MAP.json: which marker of the file plays which facecap marker (a processed folder needs none)");
  cmd->add_option("--face", a->face, "default | geoface | geoface:DIR | face.json | mesh")->capture_default_str();
  cmd->add_option("--units", a->units, "Units of the file's coordinates (default: the file's own; CSV: mm)")
      ->check(CLI::IsMember({"mm", "cm", "m"}));
  cmd->add_option("--fps", a->fps, "Frame rate (default: the file's)");
  cmd->add_option("--neutral-frames", a->neutral,
                  "FIRST-LAST: frames (0-based, inclusive) of a still neutral face (default: the first still second)");
}

ImportOptions ParseImportOptions(const TrajectoryArgs& a) {
  ImportOptions o;
  o.face = a.face;
  if (!a.neutral.empty()) {
    const auto dash = a.neutral.find('-');
    if (dash == std::string::npos || !ParseInt(a.neutral.substr(0, dash), &o.neutral_first) ||
        !ParseInt(a.neutral.substr(dash + 1), &o.neutral_last)) {
      throw InputError("--neutral-frames " + a.neutral + ": expected FIRST-LAST, e.g. 0-29");
    }
  }
  return o;
}

void PrintNotices(const MarkerTrajectories& t) {
  for (const std::string& n : t.notices) std::cerr << "facecap-cli: note: " << n << "\n";
}

// A file (.c3d, .trc, .csv) or a processed folder's markers, with the reading options.
MarkerTrajectories ReadAny(const std::string& file, const std::string& units, double fps) {
  TrajectoryReadOptions ro;
  ro.units = units;
  if (fps != 0.0) {
    if (!(fps > 0.0)) throw InputError("--fps must be > 0");
    ro.rate_hz = fps;
  }
  if (std::filesystem::is_directory(file)) {
    MarkerTrajectories t = LoadProcessedMarkers(file);
    if (fps > 0.0) t.rate_hz = fps;
    return t;
  }
  MarkerTrajectories t = ReadTrajectories(file, ro);
  PrintNotices(t);
  return t;
}

// The trajectories and their marker map: a file with --markers, or a processed folder, whose
// markers are the face's own (each plays itself).
std::pair<MarkerTrajectories, MarkerMap> ReadInput(const TrajectoryArgs& a) {
  if (!std::filesystem::is_directory(a.file) && a.map.empty()) {
    throw InputError(a.file + ": give --markers MAP.json saying which marker plays which facecap marker");
  }
  MarkerTrajectories t = ReadAny(a.file, a.units, a.fps);
  MarkerMap map;
  if (!a.map.empty()) {
    map = MarkerMap::Load(a.map);
  } else {
    for (const std::string& name : t.names) map.facecap_to_external.emplace_back(name, name);
  }
  return {std::move(t), std::move(map)};
}

}  // namespace

void AddImportCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("import", "Drive the face from external 3-D marker trajectories (C3D, TRC, CSV)");
  struct Args {
    TrajectoryArgs in;
    std::string out, performer;
    bool json = false, no_calibrate = false;
  };
  auto a = std::make_shared<Args>();
  AddTrajectoryOptions(cmd, &a->in);
  cmd->add_option("--out", a->out, "Output folder")->required();
  cmd->add_option("--performer", a->performer,
                  "performer.json from calibrate-performer (default: fit the performer from this take)");
  cmd->add_flag("--no-calibrate", a->no_calibrate,
                "Solve with the face's own marker model (no performer fitted from the take)");
  cmd->add_flag("--json", a->json, "Print the summary as JSON");
  cmd->callback([a]() {
    if (!a->performer.empty() && a->no_calibrate) throw InputError("--performer and --no-calibrate: give one");
    ImportOptions o = ParseImportOptions(a->in);
    o.performer_file = a->performer;
    o.calibrate = !a->no_calibrate;
    const auto [t, map] = ReadInput(a->in);
    const ImportSummary s = ImportTrajectories(t, a->in.file, map, a->out, o);
    if (a->json) {
      std::cout << s.ToJson().dump(2) << "\n";
    } else {
      std::cout << s.ToJson().dump() << "\nwrote " << a->out << "/{markers.csv,dofs.csv,script.fcs,expression.csv}\n";
    }
  });
}

void AddCalibratePerformerCommand(CLI::App& app) {
  auto* cmd =
      app.add_subcommand("calibrate-performer",
                         "Fit a performer's own marker model (gains, cross terms, ranges) from a range-of-motion take");
  struct Args {
    TrajectoryArgs in;
    std::string out;
  };
  auto a = std::make_shared<Args>();
  AddTrajectoryOptions(cmd, &a->in);
  cmd->add_option("--out", a->out, "performer.json to write")->required();
  cmd->callback([a]() {
    const ImportOptions o = ParseImportOptions(a->in);
    const auto [t, map] = ReadInput(a->in);
    ImportSummary s;
    const PerformerModel m = CalibratePerformer(t, a->in.file, map, o, &s);
    m.Save(a->out, LoadFace(o.face).face.mm_per_unit);
    std::cout << "fitted the performer of " << a->in.file << " from " << m.frames << " frames: IK residual median "
              << m.residual_mm_median_before << " -> " << m.residual_mm_median_after << " mm, p95 "
              << m.residual_mm_p95_before << " -> " << m.residual_mm_p95_after << " mm, frames pinned at a bound "
              << 100.0 * m.pinned_fraction_before << " -> " << 100.0 * m.pinned_fraction_after << " %\n"
              << s.ToJson()["performer"].dump() << "\nwrote " << a->out << "\n";
  });
}

namespace {

// One output of `export`: its option, its help, and how it writes the processed folder DIR to
// OUT. Another format is one more entry.
struct ExportTarget {
  std::string option;
  std::string help;
  std::function<void(const std::filesystem::path& dir, const std::filesystem::path& out)> write;
};

// The face for --gltf (set from the export verb's --face before the targets run).
std::string& ExportFace() {
  static std::string face = "default";
  return face;
}

std::vector<ExportTarget> ExportTargets() {
  return {
      {"--c3d", "C3D file (Intel, float storage, mm)",
       [](const auto& dir, const auto& out) { WriteC3d(LoadProcessedMarkers(dir), out); }},
      {"--trc", "TRC file (mm)", [](const auto& dir, const auto& out) { WriteTrc(LoadProcessedMarkers(dir), out); }},
      {"--csv", "Wide CSV file (time, NAME_x, NAME_y, NAME_z, …; mm; blank = missing)",
       [](const auto& dir, const auto& out) { WriteWideCsv(LoadProcessedMarkers(dir), out); }},
      {"--gltf", "glTF 2.0 binary (.glb): the face (--face) with the solved performance (dofs.csv) as an animation",
       [](const auto& dir, const auto& out) {
         GltfRequest r;
         r.face = ExportFace();
         r.dofs_csv = std::filesystem::path(dir) / "dofs.csv";
         if (!std::filesystem::exists(r.dofs_csv)) {
           throw InputError(r.dofs_csv.string() + ": not found; export --gltf needs a `process` output folder");
         }
         r.out = out;
         RunGltf(r, std::cout);
       }},
  };
}

}  // namespace

void AddMarkersCommand(CLI::App& app) {
  auto* cmd =
      app.add_subcommand("markers", "What a marker file holds: frames, markers, rate, units, valid samples, times");
  struct Args {
    std::string file, units;
    double fps = 0.0;
    bool json = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("FILE", a->file, ".c3d, .trc or .csv, or a processed session folder")->required();
  cmd->add_option("--units", a->units, "Units of the file's coordinates (default: the file's own; CSV: mm)")
      ->check(CLI::IsMember({"mm", "cm", "m"}));
  cmd->add_option("--fps", a->fps, "Frame rate (default: the file's)");
  cmd->add_flag("--json", a->json, "Print it as JSON");
  cmd->callback([a]() {
    const MarkerTrajectories t = ReadAny(a->file, a->units, a->fps);
    Json valid = Json::object();
    long valid_samples = 0;
    for (int j = 0; j < t.markers(); ++j) {
      long n = 0;
      for (const std::vector<bool>& v : t.valid) n += v[static_cast<size_t>(j)] ? 1 : 0;
      valid[t.names[static_cast<size_t>(j)]] = n;
      valid_samples += n;
    }
    const Json out = {{"file", a->file},
                      {"frames", t.frames()},
                      {"markers", t.markers()},
                      {"names", t.names},
                      {"rate_hz", t.rate_hz},
                      {"source_units", t.source_units},
                      {"samples", static_cast<long>(t.frames()) * t.markers()},
                      {"valid_samples", valid_samples},
                      {"valid_per_marker", valid},
                      {"first_time_s", t.frames() > 0 ? t.time_s.front() : 0.0},
                      {"last_time_s", t.frames() > 0 ? t.time_s.back() : 0.0},
                      {"residuals", !t.residual_mm.empty()},
                      {"notices", t.notices}};
    if (a->json) {
      std::cout << out.dump(2) << "\n";
      return;
    }
    std::cout << a->file << ": " << t.frames() << " frames of " << t.markers() << " markers at " << t.rate_hz << " Hz ("
              << t.source_units << "), " << (t.frames() > 0 ? t.time_s.front() : 0.0) << " to "
              << (t.frames() > 0 ? t.time_s.back() : 0.0) << " s; " << valid_samples << " of "
              << static_cast<long>(t.frames()) * t.markers() << " samples valid\n";
    for (int j = 0; j < t.markers(); ++j) {
      std::cout << "  " << t.names[static_cast<size_t>(j)] << ": " << valid[t.names[static_cast<size_t>(j)]].get<long>()
                << " valid\n";
    }
  });
}

void AddConvertCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("convert", "Convert marker trajectories between C3D, TRC and CSV (written in mm)");
  struct Args {
    std::string in, out, units;
    double fps = 0.0;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("IN", a->in, ".c3d, .trc or .csv, or a processed session folder")->required();
  cmd->add_option("OUT", a->out, ".c3d, .trc or .csv (by its extension)")->required();
  cmd->add_option("--units", a->units, "Units of IN's coordinates (default: the file's own; CSV: mm)")
      ->check(CLI::IsMember({"mm", "cm", "m"}));
  cmd->add_option("--fps", a->fps, "Frame rate (default: IN's)");
  cmd->callback([a]() {
    std::error_code ec;
    if (std::filesystem::equivalent(a->in, a->out, ec)) {
      throw InputError("convert: " + a->out + " is " + a->in + " itself; write to another file");
    }
    const MarkerTrajectories t = ReadAny(a->in, a->units, a->fps);
    WriteTrajectories(t, a->out);
    std::cout << "wrote " << a->out << ": " << t.frames() << " frames of " << t.markers() << " markers at " << t.rate_hz
              << " Hz, in mm (from " << a->in << ", " << t.source_units << ")\n";
  });
}

void AddExportCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("export", "Write the tracked markers of a processed session (gaps where lost)");
  struct Args {
    std::string dir;
    std::vector<std::string> outs;
    std::vector<ExportTarget> targets = ExportTargets();
  };
  auto a = std::make_shared<Args>();
  a->outs.resize(a->targets.size());
  cmd->add_option("DIR", a->dir, "A `process` output folder, or a session folder processed into itself")->required();
  auto* group = cmd->add_option_group("output", "What to write (exactly one)");
  for (std::size_t i = 0; i < a->targets.size(); ++i) {
    group->add_option(a->targets[i].option, a->outs[i], a->targets[i].help);
  }
  group->require_option(1);
  cmd->add_option("--face", ExportFace(), "With --gltf: the face the session was solved on")->capture_default_str();
  cmd->callback([a]() {
    for (std::size_t i = 0; i < a->targets.size(); ++i) {
      if (a->outs[i].empty()) continue;
      a->targets[i].write(a->dir, a->outs[i]);
      std::cout << "wrote " << a->outs[i] << "\n";
    }
  });
}

}  // namespace facecap::cli
