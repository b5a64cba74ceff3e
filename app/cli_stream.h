// `facecap-cli stream`: play a script or a dofs.csv to an OSC receiver (src/stream).
#pragma once

#include <CLI/CLI.hpp>
#include <filesystem>
#include <iosfwd>
#include <string>

namespace facecap::cli {

struct StreamRequest {
  std::string to;                   // HOST:PORT of an OSC receiver (and/or livelink)
  std::string livelink;             // HOST[:PORT] of Unreal's Live Link Face source (port 11111)
  std::string subject = "facecap";  // the Live Link subject name
  std::string face;                 // empty: the script's face, else "default"
  std::filesystem::path script;     // exactly one of script and dofs_csv
  std::filesystem::path dofs_csv;
  bool vmc = false;
  bool no_dofs = false;           // leave out /facecap/dof
  std::filesystem::path mapping;  // empty: assets/stream/blendmap.json
  bool realtime = false;          // pace frames by their times (else as fast as possible)
  double fps = 0.0;               // script sampling rate; 0: the script's fps
  double rate = 0.0;              // at most this many bundles per second; 0: every frame
  bool json = false;
};

// Streams and prints a summary; returns the exit code (1 when any send failed).
int RunStream(const StreamRequest& request, std::ostream& out);

void AddStreamCommand(CLI::App& app);

}  // namespace facecap::cli
