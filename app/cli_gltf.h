// `facecap-cli gltf`: the face (and a performance) as a binary glTF 2.0 file (src/gltf).
#pragma once

#include <CLI/CLI.hpp>
#include <filesystem>
#include <iosfwd>
#include <string>

namespace facecap::cli {

// One export, as the verb (and later `export --gltf` and the GUI) asks for it. At most one of
// `script`, `dofs_csv` and `demo` names the performance; none exports the face alone.
struct GltfRequest {
  std::string face = "default";
  std::filesystem::path script;    // a muscle-parameter script (.fcs)
  std::filesystem::path dofs_csv;  // a process output's dofs.csv
  bool demo = false;               // the six expressions in turn (ExpressionPerformance)
  std::filesystem::path out;
  bool json = false;
  bool morph_normals = true;
};

// Runs the export and prints the summary (a line, or JSON) on `out`; returns the exit code.
// Bad input throws facecap::InputError.
int RunGltf(const GltfRequest& request, std::ostream& out);

void AddGltfCommand(CLI::App& app);

}  // namespace facecap::cli
