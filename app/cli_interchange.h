// `facecap-cli import` (external 3-D marker trajectories → DOFs, pipeline/import.h) and
// `facecap-cli calibrate-performer` (a take → performer.json, ik/performer.h) and
// `facecap-cli export` (a processed session's tracked markers → C3D / TRC / CSV).
#pragma once

#include <CLI/CLI.hpp>

namespace facecap::cli {

void AddImportCommand(CLI::App& app);
void AddExportCommand(CLI::App& app);
void AddMarkersCommand(CLI::App& app);
void AddConvertCommand(CLI::App& app);
void AddCalibratePerformerCommand(CLI::App& app);

}  // namespace facecap::cli
