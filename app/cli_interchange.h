// `facecap-cli import` (external 3-D marker trajectories → DOFs, pipeline/import.h) and
// `facecap-cli export` (a processed session's tracked markers → C3D / TRC / CSV).
#pragma once

#include <CLI/CLI.hpp>

namespace facecap::cli {

void AddImportCommand(CLI::App& app);
void AddExportCommand(CLI::App& app);

}  // namespace facecap::cli
