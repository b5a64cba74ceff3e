#include "muscle/performance.h"

#include <cmath>
#include <sstream>

#include "muscle/face_model.h"
#include "util/csv.h"
#include "util/error.h"
#include "util/file_util.h"

namespace facecap {

void Performance::Validate(int dof_count) const {
  const std::string where = source.empty() ? "performance" : source;
  if (times.empty()) throw InputError(where + ": no keyframes; a performance needs at least one");
  if (times.size() != dofs.size()) {
    throw InputError(where + ": " + std::to_string(times.size()) + " times for " + std::to_string(dofs.size()) +
                     " DOF vectors");
  }
  if (interpolation == Interpolation::kCubic) {
    throw InputError(where + ": cubic interpolation must be resampled first (PerformanceFromScript)");
  }
  for (size_t i = 0; i < times.size(); ++i) {
    if (!std::isfinite(times[i]) || (i > 0 && !(times[i] > times[i - 1]))) {
      throw InputError(where + ": keyframe " + std::to_string(i) + ": times must be finite and strictly increasing");
    }
    if (dofs[i].size() != dof_count || !dofs[i].allFinite()) {
      throw InputError(where + ": keyframe " + std::to_string(i) + ": expected " + std::to_string(dof_count) +
                       " finite DOF values, got " + std::to_string(dofs[i].size()));
    }
  }
}

Performance PerformanceFromScript(const Script& script, const FaceModel& face) {
  script.Validate();
  const std::vector<int> mapping = MapScriptDofs(script, face.DofNames());
  Performance p;
  p.source = script.source_name.empty() ? "script" : script.source_name;
  if (script.interpolation == Interpolation::kCubic) {
    p.interpolation = Interpolation::kLinear;
    const double t0 = script.times.front();
    const double t1 = script.times.back();
    const double dt = 1.0 / script.fps;
    for (long i = 0;; ++i) {
      const double t = t0 + static_cast<double>(i) * dt;
      if (t >= t1 - 1e-9 * std::max(1.0, std::abs(t1))) break;
      p.times.push_back(t);
      p.dofs.push_back(SampleFaceDofs(script, mapping, face.DofCount(), t));
    }
    p.times.push_back(t1);
    p.dofs.push_back(SampleFaceDofs(script, mapping, face.DofCount(), t1));
  } else {
    p.interpolation = script.interpolation;
    for (double t : script.times) {
      p.times.push_back(t);
      p.dofs.push_back(SampleFaceDofs(script, mapping, face.DofCount(), t));
    }
  }
  return p;
}

Performance ParseDofsCsv(const std::string& text, const std::string& source, const FaceModel& face,
                         bool ignore_unknown_dofs) {
  const CsvTable table = ParseCsvTable(text, source);
  const int time_col = table.Column("time_s"), frame_col = table.Column("frame");
  if (time_col < 0) {
    throw InputError(source + ": the header has no 'time_s' column (expected frame,time_s,<DOF names>)");
  }
  std::vector<int> column_dof;  // per column: face DOF index, −1 ignored
  std::vector<std::string> unknown;
  for (const std::string& name : table.columns) {
    const bool other = name == "time_s" || name == "frame" || name == "ik_residual_mm";
    const int d = other ? -1 : face.DofIndex(name);
    if (!other && d < 0) unknown.push_back(name);
    column_dof.push_back(d);
  }
  if (!unknown.empty() && !ignore_unknown_dofs) {
    std::string names;
    for (const auto& u : unknown) names += (names.empty() ? "" : ", ") + u;
    throw InputError(source + ": DOF column(s) " + names + " not in the face '" + face.name + "'");
  }
  if (table.rows.empty()) throw InputError(source + ": no data rows after the header");
  Performance p;
  p.source = source;
  p.interpolation = Interpolation::kLinear;
  for (size_t r = 0; r < table.rows.size(); ++r) {
    Eigen::VectorXd dofs = face.NeutralDofs();
    for (size_t c = 0; c < column_dof.size(); ++c) {
      if (column_dof[c] >= 0) dofs[column_dof[c]] = table.Number(r, static_cast<int>(c));
    }
    const double t = table.Number(r, time_col);
    if (!p.times.empty() && !(t > p.times.back())) {
      throw InputError(source + ":" + std::to_string(table.lines[r]) + ": time_s " +
                       table.rows[r][static_cast<size_t>(time_col)] + " is not after the previous row's");
    }
    p.times.push_back(t);
    p.dofs.push_back(face.ClampDofs(dofs));
    if (frame_col >= 0) {
      const double f = table.Number(r, frame_col);
      if (f != std::floor(f) || std::abs(f) > 1e15) {
        throw InputError(source + ":" + std::to_string(table.lines[r]) + ": frame " +
                         table.rows[r][static_cast<size_t>(frame_col)] + " is not a whole number");
      }
      p.frames.push_back(static_cast<long>(f));
    }
  }
  return p;
}

Performance LoadDofsCsv(const std::filesystem::path& path, const FaceModel& face, bool ignore_unknown_dofs) {
  return ParseDofsCsv(ReadTextFile(path), path.string(), face, ignore_unknown_dofs);
}

std::string DofsCsvHeader(const std::vector<std::string>& dof_names, bool with_residual) {
  std::string out = "frame,time_s";
  for (const std::string& d : dof_names) out += "," + d;
  return out + (with_residual ? ",ik_residual_mm\n" : "\n");
}

std::string DofsCsvRow(long frame, double time_s, const Eigen::VectorXd& dofs, const double* residual_mm) {
  std::ostringstream out;
  out.precision(9);
  out << frame << "," << time_s;
  for (Eigen::Index k = 0; k < dofs.size(); ++k) out << "," << dofs[k];
  if (residual_mm != nullptr) out << "," << *residual_mm;
  out << "\n";
  return out.str();
}

}  // namespace facecap
