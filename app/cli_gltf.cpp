#include "cli_gltf.h"

#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "gltf/gltf_export.h"
#include "muscle/face_io.h"
#include "muscle/presets.h"
#include "muscle/script.h"
#include "util/error.h"

namespace facecap::cli {

int RunGltf(const GltfRequest& r, std::ostream& out) {
  if (r.out.empty()) throw InputError("gltf: --out OUT.glb is required");
  const int sources = (r.script.empty() ? 0 : 1) + (r.dofs_csv.empty() ? 0 : 1) + (r.demo ? 1 : 0);
  if (sources > 1) throw InputError("gltf: give at most one of --script, --dofs and --demo");
  const LoadedFace loaded = LoadFace(r.face);
  std::unique_ptr<Performance> performance;
  if (!r.script.empty()) {
    performance = std::make_unique<Performance>(PerformanceFromScript(LoadScript(r.script), loaded.face));
  } else if (!r.dofs_csv.empty()) {
    performance = std::make_unique<Performance>(LoadDofsCsv(r.dofs_csv, loaded.face));
  } else if (r.demo) {
    performance = std::make_unique<Performance>(
        PerformanceFromScript(ExpressionPerformance(loaded.face, loaded.presets), loaded.face));
  }
  GltfOptions options;
  options.morph_normals = r.morph_normals;
  const GltfSummary s = ExportGltf(loaded, performance.get(), r.out, options);
  if (r.json) {
    nlohmann::json j = {{"out", r.out.string()},    {"vertices", s.vertices},
                        {"triangles", s.triangles}, {"morph_targets", s.morph_targets},
                        {"joints", s.joints},       {"eyes", s.eyes},
                        {"keyframes", s.keyframes}, {"duration_s", s.duration_s},
                        {"bytes", s.bytes}};
    out << j.dump(2) << "\n";
  } else {
    out << "wrote " << r.out.string() << ": " << s.Report() << "\n";
  }
  return 0;
}

void AddGltfCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("gltf",
                                 "Export the face (mesh, one morph target per muscle, jaw joint, "
                                 "eyes) and a performance as glTF 2.0 (.glb)");
  auto r = std::make_shared<GltfRequest>();
  auto no_normals = std::make_shared<bool>(false);
  cmd->add_option("--face", r->face, "default | geoface | geoface:DIR | face.json | mesh")->capture_default_str();
  auto* script = cmd->add_option("--script", r->script, "Muscle-parameter script (.fcs) to animate");
  auto* dofs = cmd->add_option("--dofs", r->dofs_csv, "A process output's dofs.csv to animate");
  auto* demo = cmd->add_flag("--demo", r->demo, "Animate the six expressions in turn");
  script->excludes(dofs)->excludes(demo);
  dofs->excludes(demo);
  cmd->add_option("--out", r->out, "Output .glb file")->required();
  cmd->add_flag("--json", r->json, "Print the summary as JSON");
  cmd->add_flag("--no-morph-normals", *no_normals, "Leave NORMAL deltas out of the morph targets");
  cmd->callback([r, no_normals]() {
    GltfRequest req = *r;
    req.morph_normals = !*no_normals;
    RunGltf(req, std::cout);
  });
}

}  // namespace facecap::cli
