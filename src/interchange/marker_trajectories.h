// Labelled 3-D marker trajectories exchanged with optical motion-capture systems and tools
// (C3D, TRC, wide CSV; docs/formats.md "Marker trajectories"). Positions are millimetres in the
// file's own world frame; a sample that is missing (occluded, not reconstructed) has valid = false
// and NaN coordinates. Readers convert the file's units to mm; writers write mm.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

namespace facecap {

struct MarkerTrajectories {
  std::vector<std::string> names;              // one per marker, unique, non-empty
  double rate_hz = 0.0;                        // nominal sample rate (> 0)
  std::vector<double> time_s;                  // one per frame, strictly increasing
  std::vector<Eigen::Matrix3Xd> positions_mm;  // one 3 × markers matrix per frame
  std::vector<std::vector<bool>> valid;        // [frame][marker]
  // Optional: [frame](marker) reconstruction residual in mm (C3D); empty when the file has none.
  std::vector<Eigen::VectorXd> residual_mm;
  std::string source_units = "mm";  // the units the file was written in (for reports)
  // What the reader forgave, for people (a C3D header promising more frames than the data
  // holds); each names the file.
  std::vector<std::string> notices;

  int frames() const { return static_cast<int>(time_s.size()); }
  int markers() const { return static_cast<int>(names.size()); }
  int Index(const std::string& name) const;  // −1 when absent
  // Appends a frame (positions of invalid samples are set to NaN).
  void AddFrame(double time, const Eigen::Matrix3Xd& positions, const std::vector<bool>& valid_flags);
  // Throws InputError (naming `source`) on inconsistent sizes, duplicate or empty names, a rate
  // that is not > 0, times that do not increase, or non-finite valid samples.
  void Validate(const std::string& source) const;
};

// Millimetres per unit for "mm", "cm", "m" (case-insensitive, surrounding spaces ignored);
// throws InputError naming `source` for anything else.
double MmPerUnit(const std::string& units, const std::string& source);

struct TrajectoryReadOptions {
  std::string units;     // overrides the file's units ("" = the file's own; CSV files are mm)
  double rate_hz = 0.0;  // overrides the file's rate (> 0); needed for a one-row CSV
};

// Reads a .c3d, .trc or .csv file (chosen by extension, case-insensitive). Every problem —
// unknown extension, truncated file, wrong counts, bad parameter section — is an InputError that
// names the file and what is wrong; no input makes it crash.
MarkerTrajectories ReadTrajectories(const std::filesystem::path& path, const TrajectoryReadOptions& options = {});
// Writes by extension (.c3d float storage, .trc, .csv), atomically.
void WriteTrajectories(const MarkerTrajectories& trajectories, const std::filesystem::path& path);

}  // namespace facecap
