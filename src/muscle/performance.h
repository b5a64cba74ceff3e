// A performance: times and one full face DOF vector per time, from a script or from the DOF
// table the pipeline writes (dofs.csv, and a synthetic session's dofs_truth.csv), read and
// written here alone (docs/formats.md).
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "muscle/script.h"

namespace facecap {

class FaceModel;

struct Performance {
  std::vector<double> times;  // seconds, strictly increasing
  std::vector<Eigen::VectorXd> dofs;
  std::vector<long> frames;  // each row's frame number, from a DOF table's frame column (else empty)
  Interpolation interpolation = Interpolation::kLinear;  // kStep or kLinear
  std::string source;                                    // for messages

  // Throws InputError when counts disagree, times are not increasing or values not finite.
  void Validate(int dof_count) const;
};

// The script's keys in face DOF order (unlisted DOFs are 0). Step and linear scripts keep their
// keys; a cubic script is resampled at its fps (and at its last key) and exported as LINEAR.
Performance PerformanceFromScript(const Script& script, const FaceModel& face);

// A DOF table: `frame,time_s,<DOF names…>[,ik_residual_mm]`, one row per solved frame. Columns
// the face lacks are an InputError naming them (or, with `ignore_unknown_dofs`, left out: a
// synthetic session's truth read for another face); missing face DOFs are at their neutral;
// DOFs are clamped to their bounds.
Performance LoadDofsCsv(const std::filesystem::path& path, const FaceModel& face, bool ignore_unknown_dofs = false);
Performance ParseDofsCsv(const std::string& text, const std::string& source, const FaceModel& face,
                         bool ignore_unknown_dofs = false);

// Writing one: the header, and a row (9 significant digits) with the residual column when
// `residual_mm` is given, as the header must say.
std::string DofsCsvHeader(const std::vector<std::string>& dof_names, bool with_residual);
std::string DofsCsvRow(long frame, double time_s, const Eigen::VectorXd& dofs, const double* residual_mm = nullptr);

}  // namespace facecap
