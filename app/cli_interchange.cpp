#include "cli_interchange.h"

#include "cli_gltf.h"

#include <filesystem>
#include <functional>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "interchange/c3d.h"
#include "interchange/trc.h"
#include "interchange/wide_csv.h"
#include "pipeline/import.h"
#include "util/error.h"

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
    try {
      if (dash == std::string::npos) throw std::invalid_argument("no dash");
      std::size_t used = 0;
      o.neutral_first = std::stoi(a.neutral.substr(0, dash), &used);
      if (used != dash) throw std::invalid_argument("junk");
      const std::string tail = a.neutral.substr(dash + 1);
      o.neutral_last = std::stoi(tail, &used);
      if (used != tail.size()) throw std::invalid_argument("junk");
    } catch (const std::exception&) {
      throw InputError("--neutral-frames " + a.neutral + ": expected FIRST-LAST, e.g. 0-29");
    }
  }
  return o;
}

// The trajectories and their marker map: a file with --markers, or a processed folder, whose
// markers are the face's own (each plays itself).
std::pair<MarkerTrajectories, MarkerMap> ReadInput(const TrajectoryArgs& a) {
  TrajectoryReadOptions ro;
  ro.units = a.units;
  if (a.fps != 0.0) {
    if (!(a.fps > 0.0)) throw InputError("--fps must be > 0");
    ro.rate_hz = a.fps;
  }
  if (std::filesystem::is_directory(a.file)) {
    MarkerTrajectories t = LoadProcessedMarkers(a.file);
    if (a.fps > 0.0) t.rate_hz = a.fps;
    MarkerMap map;
    if (!a.map.empty()) {
      map = MarkerMap::Load(a.map);
    } else {
      for (const std::string& name : t.names) map.facecap_to_external.emplace_back(name, name);
    }
    return {std::move(t), std::move(map)};
  }
  if (a.map.empty()) throw InputError(a.file + ": give --markers MAP.json saying which marker plays which facecap marker");
  return {ReadTrajectories(a.file, ro), MarkerMap::Load(a.map)};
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
  auto* cmd = app.add_subcommand(
      "calibrate-performer",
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
              << m.residual_mm_p95_before << " -> " << m.residual_mm_p95_after << " mm\n"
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
