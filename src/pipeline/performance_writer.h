// The files a solved performance leaves in its output folder (docs/formats.md, "Processing
// output"), written the same way by `facecap-cli process` (camera sessions) and `import` (marker
// trajectories): markers.csv (world markers with lost flags), dofs.csv, head_pose.csv (the
// filtered head pose of each solved frame), script.fcs (the
// muscle-parameter script), expression.csv (expression curves), template.json (with the neutral
// reference) and rbf.json.
#pragma once

#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "muscle/script.h"
#include "pipeline/pipeline.h"

namespace facecap {

class PerformanceWriter {
 public:
  PerformanceWriter(const FaceModel& face, const MarkerTemplate& marker_template, double fps);

  // One frame: its markers row always; its DOFs and head-pose rows, script key and expression
  // once the neutral exists (r.neutral_ready).
  void Add(long frame, const FrameRecord& r);
  // Writes every file into `out_dir` (created when missing); each file atomically.
  void Write(const std::filesystem::path& out_dir, const Pipeline& pipeline) const;

  const std::vector<double>& ik_residuals_mm() const { return residuals_; }  // solved frames

 private:
  std::string face_name_;
  std::vector<std::string> marker_names_;
  std::ostringstream markers_csv_, dofs_csv_, head_pose_csv_;
  Script script_;
  std::vector<long> frames_;
  std::vector<double> times_;
  std::vector<ExpressionEstimate> curves_;
  std::vector<double> residuals_;
};

}  // namespace facecap
