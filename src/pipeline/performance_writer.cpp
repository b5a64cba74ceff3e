#include "pipeline/performance_writer.h"

#include "muscle/performance.h"
#include "util/error.h"
#include "util/file_util.h"

namespace facecap {

PerformanceWriter::PerformanceWriter(const FaceModel& face, const MarkerTemplate& marker_template, double fps)
    : face_name_(face.name) {
  markers_csv_.precision(9);
  dofs_csv_.precision(9);
  markers_csv_ << "frame,time_s";
  for (const TemplateMarker& m : marker_template.markers) {
    marker_names_.push_back(m.name);
    markers_csv_ << "," << m.name << "_x," << m.name << "_y," << m.name << "_z," << m.name << "_lost";
  }
  markers_csv_ << "\n";
  const std::vector<std::string> dof_names = face.DofNames();
  dofs_csv_ << DofsCsvHeader(dof_names, /*with_residual=*/true);
  // The layout of a synthetic session's head_pose_truth.csv: world_from_head, row-major.
  head_pose_csv_.precision(9);
  head_pose_csv_ << "frame,time_s,r00,r01,r02,r10,r11,r12,r20,r21,r22,tx,ty,tz\n";
  script_.fps = fps;
  script_.face = face.name;
  script_.dof_names = dof_names;
}

void PerformanceWriter::Add(long frame, const FrameRecord& r) {
  const int n = static_cast<int>(marker_names_.size());
  markers_csv_ << frame << "," << r.time_s;
  for (int j = 0; j < n; ++j) {
    const bool lost = !r.tracking || r.lost[j];
    markers_csv_ << "," << r.world_mm(0, j) << "," << r.world_mm(1, j) << "," << r.world_mm(2, j) << ","
                 << (lost ? 1 : 0);
  }
  markers_csv_ << "\n";
  if (!r.neutral_ready) return;
  dofs_csv_ << DofsCsvRow(frame, r.time_s, r.dofs, &r.ik.residual_mm);
  const Eigen::Isometry3d world_from_head = r.head_from_world.inverse();
  head_pose_csv_ << frame << "," << r.time_s;
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) head_pose_csv_ << "," << world_from_head.linear()(row, col);
  }
  for (int k = 0; k < 3; ++k) head_pose_csv_ << "," << world_from_head.translation()[k];
  head_pose_csv_ << "\n";
  if (script_.times.empty() || r.time_s > script_.times.back()) script_.AddKey(r.time_s, r.dofs);
  frames_.push_back(frame);
  times_.push_back(r.time_s);
  curves_.push_back(r.expression);
  residuals_.push_back(r.ik.residual_mm);
}

void PerformanceWriter::Write(const std::filesystem::path& out_dir, const Pipeline& pipeline) const {
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) throw InputError(out_dir.string() + ": cannot create the output folder (" + ec.message() + ")");
  WriteFileAtomic(out_dir / "markers.csv", markers_csv_.str());
  WriteFileAtomic(out_dir / "dofs.csv", dofs_csv_.str());
  WriteFileAtomic(out_dir / "head_pose.csv", head_pose_csv_.str());
  if (!script_.times.empty()) SaveScript(script_, out_dir / "script.fcs");
  WriteExpressionCurves(out_dir / "expression.csv", pipeline.expression_estimator().names(), frames_, times_, curves_);
  pipeline.marker_template().Save(out_dir / "template.json");
  if (!pipeline.marker_map().empty()) {
    RbfFile rbf;
    rbf.map = pipeline.marker_map();
    rbf.face = face_name_;
    rbf.marker_names = marker_names_;
    SaveRbf(rbf, out_dir / "rbf.json");
  }
}

}  // namespace facecap
