// `facecap-cli synth`: render a synthetic performance (src/synth) into a session folder.
#pragma once

#include <CLI/CLI.hpp>

namespace facecap::cli {

void AddSynthCommand(CLI::App& app);

}  // namespace facecap::cli
