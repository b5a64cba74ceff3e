#include "ik/expression.h"

#include <cmath>
#include <limits>
#include <sstream>

#include "util/error.h"
#include "util/file_util.h"

namespace facecap {

ExpressionEstimator::ExpressionEstimator(const FaceDeformer* deformer, const ExpressionPresets& presets,
                                         const ExpressionOptions& options)
    : deformer_(deformer), options_(options), names_(presets.names), presets_(presets.dofs) {
  const FaceModel& face = deformer_->face();
  const std::vector<Dof> dofs = face.Dofs();
  weights_ = Eigen::VectorXd::Ones(static_cast<Eigen::Index>(dofs.size()));
  for (size_t i = 0; i < dofs.size(); ++i) {
    const double range = dofs[i].max - dofs[i].min;
    if (dofs[i].type == DofType::kGaze || dofs[i].type == DofType::kLid) {
      weights_[static_cast<Eigen::Index>(i)] = 0.0;
    } else if (options_.normalise_dofs && range > 0.0) {
      weights_[static_cast<Eigen::Index>(i)] = 1.0 / range;
    }
  }
  for (const Eigen::VectorXd& p : presets_) {
    if (p.size() != weights_.size()) {
      throw InputError("expression presets do not match the face's " + std::to_string(weights_.size()) + " DOFs");
    }
  }
  if (presets_.size() < 2) throw InputError("expression estimation needs at least two presets");
  if (options_.space == ExpressionSpace::kMarkers) {
    if (face.rig.markers.empty()) {
      throw InputError("expression estimation in marker space needs markers on face '" + face.name + "'");
    }
    for (const Eigen::VectorXd& p : presets_) preset_markers_.push_back(Markers(p));
  }
}

Eigen::Matrix3Xd ExpressionEstimator::Markers(const Eigen::VectorXd& dofs) const {
  const auto& markers = deformer_->face().rig.markers;
  Eigen::Matrix3Xd out(3, static_cast<Eigen::Index>(markers.size()));
  for (size_t j = 0; j < markers.size(); ++j) {
    out.col(static_cast<Eigen::Index>(j)) = deformer_->DeformVertex(dofs, markers[j].vertex);
  }
  if (correction_.size() != 0) {
    const Eigen::VectorXd d = dofs - deformer_->face().NeutralDofs();
    for (Eigen::Index j = 0; j < out.cols(); ++j) out.col(j) += correction_.middleRows(3 * j, 3) * d;
  }
  return out;
}

void ExpressionEstimator::SetCorrection(const Eigen::MatrixXd& correction) {
  const auto rows = static_cast<Eigen::Index>(3 * deformer_->face().rig.markers.size());
  if (correction.size() != 0 && (correction.rows() != rows || correction.cols() != weights_.size())) {
    throw InputError("expression estimation: a marker correction of another size than the face's markers and DOFs");
  }
  correction_ = correction.size() != 0 && correction.isZero(0.0) ? Eigen::MatrixXd() : correction;
  if (options_.space == ExpressionSpace::kMarkers) {
    preset_markers_.clear();
    for (const Eigen::VectorXd& p : presets_) preset_markers_.push_back(Markers(p));
  }
}

ExpressionEstimate ExpressionEstimator::Nearest(std::vector<double> distances) const {
  ExpressionEstimate e;
  e.distances = std::move(distances);
  double best = std::numeric_limits<double>::infinity(), second = best;
  for (size_t i = 0; i < e.distances.size(); ++i) {
    const double d = e.distances[i];
    if (d < best) {
      second = best;
      best = d;
      e.nearest = static_cast<int>(i);
    } else if (d < second) {
      second = d;
    }
  }
  e.margin = second - best;
  return e;
}

ExpressionEstimate ExpressionEstimator::Estimate(const Eigen::VectorXd& dofs) const {
  if (dofs.size() != weights_.size()) {
    throw InputError("expression estimate: DOF vector of size " + std::to_string(dofs.size()) + " for a face of " +
                     std::to_string(weights_.size()));
  }
  std::vector<double> d;
  if (options_.space == ExpressionSpace::kMarkers) {
    const Eigen::Matrix3Xd m = Markers(dofs);
    const double mm = deformer_->face().mm_per_unit;
    for (const Eigen::Matrix3Xd& p : preset_markers_) {
      d.push_back(std::sqrt((m - p).colwise().squaredNorm().mean()) * mm);
    }
  } else {
    for (const Eigen::VectorXd& p : presets_) d.push_back((dofs - p).cwiseProduct(weights_).norm());
  }
  return Nearest(std::move(d));
}

void WriteExpressionCurves(const std::filesystem::path& path, const std::vector<std::string>& names,
                           const std::vector<long>& frames, const std::vector<double>& times,
                           const std::vector<ExpressionEstimate>& estimates) {
  if (times.size() != estimates.size() || frames.size() != estimates.size()) {
    throw InputError(path.string() + ": frames, times and estimates differ in count");
  }
  std::ostringstream out;
  out.precision(9);
  out << "frame,time_s";
  for (const std::string& n : names) out << ",d_" << n;
  out << ",nearest,margin\n";
  for (size_t f = 0; f < times.size(); ++f) {
    if (estimates[f].distances.size() != names.size()) {
      throw InputError(path.string() + ": the estimate of frame " + std::to_string(frames[f]) + " has " +
                       std::to_string(estimates[f].distances.size()) + " distances for " +
                       std::to_string(names.size()) + " presets");
    }
    out << frames[f] << ',' << times[f];
    for (double d : estimates[f].distances) out << ',' << d;
    out << ',' << (estimates[f].nearest >= 0 ? names[estimates[f].nearest] : "") << ',' << estimates[f].margin << '\n';
  }
  WriteFileAtomic(path, out.str());
}

}  // namespace facecap
