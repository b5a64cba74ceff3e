// facecap-cli: the command-line face of facecap (no Qt). `facecap-cli VERB --help` for each verb.
#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>

#include "cli_commands.h"
#include "cli_gltf.h"
#include "cli_interchange.h"
#include "cli_record.h"
#include "cli_stream.h"
#include "cli_synth.h"
#include "util/error.h"

int main(int argc, char** argv) {
  CLI::App app{"facecap-cli — stereo marker capture and muscle-driven face animation"};
  app.require_subcommand(1);
  app.set_version_flag("--version", FACECAP_VERSION);
  facecap::cli::AddInfoCommand(app);
  facecap::cli::AddDeformCommand(app);
  facecap::cli::AddDemoCommand(app);
  facecap::cli::AddRbfCommands(app);
  facecap::cli::AddPersonaliseCommand(app);
  facecap::cli::AddCalibrateCommand(app);
  facecap::cli::AddCalibrateMarkersCommand(app);
  facecap::cli::AddSynthCommand(app);
  facecap::cli::AddProcessCommand(app);
  facecap::cli::AddRecordCommand(app);
  facecap::cli::AddSoakCommand(app);
  facecap::cli::AddImportCommand(app);
  facecap::cli::AddCalibratePerformerCommand(app);
  facecap::cli::AddExportCommand(app);
  facecap::cli::AddMarkersCommand(app);
  facecap::cli::AddConvertCommand(app);
  facecap::cli::AddGltfCommand(app);
  facecap::cli::AddStreamCommand(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const facecap::InputError& e) {
    std::cerr << "facecap-cli: error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "facecap-cli: internal error: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
