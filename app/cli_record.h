// `facecap-cli record SOURCE --out SESSION`: any source the GUI opens (two V4L2 webcams, IEEE-1394
// cameras, two videos, two image folders, a session) recorded as a facecap session, headless.
#pragma once

#include <CLI/CLI.hpp>

namespace facecap::cli {

void AddRecordCommand(CLI::App& app);

}  // namespace facecap::cli
