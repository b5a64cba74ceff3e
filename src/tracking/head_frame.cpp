#include "tracking/head_frame.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace facecap {

Eigen::Isometry3d PaperHeadFrame(const Eigen::Vector3d& a1, const Eigen::Vector3d& a2, const Eigen::Vector3d& a3,
                                 const Eigen::Vector3d& a4) {
  const Eigen::Vector3d r1 = (a2 - a4).normalized();
  const Eigen::Vector3d r3 = r1.cross(a3 - a1).normalized();
  const Eigen::Vector3d r2 = r3.cross(r1);
  Eigen::Isometry3d world_from_head = Eigen::Isometry3d::Identity();
  world_from_head.linear().col(0) = r1;
  world_from_head.linear().col(1) = r2;
  world_from_head.linear().col(2) = r3;
  world_from_head.translation() = 0.25 * (a1 + a2 + a3 + a4);
  return world_from_head;
}

RigidFit FitRigid(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, const std::vector<bool>& use) {
  RigidFit fit;
  std::vector<int> idx;
  for (Eigen::Index i = 0; i < source.cols() && i < target.cols(); ++i) {
    if ((use.empty() || use[static_cast<size_t>(i)]) && source.col(i).allFinite() && target.col(i).allFinite()) {
      idx.push_back(static_cast<int>(i));
    }
  }
  fit.used = static_cast<int>(idx.size());
  if (idx.size() < 3) return fit;
  Eigen::Vector3d cs = Eigen::Vector3d::Zero(), ct = Eigen::Vector3d::Zero();
  for (int i : idx) {
    cs += source.col(i);
    ct += target.col(i);
  }
  cs /= static_cast<double>(idx.size());
  ct /= static_cast<double>(idx.size());
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  double spread = 0.0;
  for (int i : idx) {
    h += (source.col(i) - cs) * (target.col(i) - ct).transpose();
    spread += (source.col(i) - cs).squaredNorm();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  // Collinear points leave a rotation about their line undetermined.
  if (!(spread > 0.0) || svd.singularValues()[1] <= 1e-9 * svd.singularValues()[0]) return fit;
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  const Eigen::Matrix3d r = svd.matrixV() * d * svd.matrixU().transpose();
  fit.target_from_source.linear() = r;
  fit.target_from_source.translation() = ct - r * cs;
  double sum = 0.0;
  for (int i : idx) sum += (fit.target_from_source * Eigen::Vector3d(source.col(i)) - target.col(i)).squaredNorm();
  fit.rms = std::sqrt(sum / static_cast<double>(idx.size()));
  fit.valid = true;
  return fit;
}

namespace {

// The largest residual of the fit over the columns in `use`; its column in *worst.
double MaxResidual(const RigidFit& fit, const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                   const std::vector<bool>& use, int* worst) {
  double max = 0.0;
  *worst = -1;
  for (Eigen::Index i = 0; i < source.cols() && i < target.cols(); ++i) {
    if (!use[static_cast<size_t>(i)] || !source.col(i).allFinite() || !target.col(i).allFinite()) continue;
    const double r = (fit.target_from_source * Eigen::Vector3d(source.col(i)) - target.col(i)).norm();
    if (r > max) {
      max = r;
      *worst = static_cast<int>(i);
    }
  }
  return max;
}

}  // namespace

RigidFit FitRigidRobust(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, const std::vector<bool>& use,
                        double outlier, int keep_out) {
  RigidFit all = FitRigid(source, target, use);
  if (!all.valid || all.used < 4 || !(outlier > 0.0)) return all;
  std::vector<bool> in(static_cast<size_t>(std::min(source.cols(), target.cols())), false);
  for (size_t i = 0; i < in.size(); ++i) in[i] = use.empty() || use[i];
  if (keep_out >= 0 && static_cast<size_t>(keep_out) < in.size() && in[static_cast<size_t>(keep_out)]) {
    std::vector<bool> rest = in;
    rest[static_cast<size_t>(keep_out)] = false;
    RigidFit fit = FitRigid(source, target, rest);
    int unused = -1;
    if (fit.valid && MaxResidual(fit, source, target, rest, &unused) <= outlier / 2.0 &&
        (fit.target_from_source * Eigen::Vector3d(source.col(keep_out)) - target.col(keep_out)).norm() >
            outlier / 2.0) {
      fit.excluded = keep_out;
      return fit;
    }
  }
  int worst = -1;
  if (MaxResidual(all, source, target, in, &worst) <= outlier) return all;
  RigidFit best;
  double best_agreement = outlier / 2.0;
  for (size_t k = 0; k < in.size(); ++k) {
    if (!in[k] || !source.col(static_cast<Eigen::Index>(k)).allFinite() ||
        !target.col(static_cast<Eigen::Index>(k)).allFinite()) {
      continue;
    }
    std::vector<bool> rest = in;
    rest[k] = false;
    RigidFit fit = FitRigid(source, target, rest);
    if (!fit.valid) continue;
    int unused = -1;
    const double agreement = MaxResidual(fit, source, target, rest, &unused);
    const double off = (fit.target_from_source * Eigen::Vector3d(source.col(static_cast<Eigen::Index>(k))) -
                        target.col(static_cast<Eigen::Index>(k)))
                           .norm();
    if (agreement <= best_agreement && off > outlier) {
      best_agreement = agreement;
      fit.excluded = static_cast<int>(k);
      best = fit;
    }
  }
  return best.valid ? best : all;
}

}  // namespace facecap
