// The verbs of facecap-cli. Each registers its subcommand and options on the CLI11 app and runs
// when chosen; errors are InputError exceptions, reported by main() on stderr with exit code 1.
#pragma once

#include <CLI/CLI.hpp>

namespace facecap::cli {

// The help of every --face option.
inline constexpr const char* kFaceHelp =
    "default | geoface | geoface:DIR | path to face.json (or its folder) | .obj/.ply/.off mesh";

void AddInfoCommand(CLI::App& app);
void AddDeformCommand(CLI::App& app);
void AddDemoCommand(CLI::App& app);
void AddRbfCommands(CLI::App& app);
void AddPersonaliseCommand(CLI::App& app);
void AddCalibrateCommand(CLI::App& app);
void AddCalibrateMarkersCommand(CLI::App& app);
void AddProcessCommand(CLI::App& app);
void AddSoakCommand(CLI::App& app);

}  // namespace facecap::cli
