#include "tracking/triangulation.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>

namespace facecap {
namespace {

double ReprojectionRms(const StereoRig& rig, const Eigen::Vector3d& x, const Eigen::Vector2d& l,
                       const Eigen::Vector2d& r) {
  return std::sqrt(0.5 * ((rig.ProjectLeft(x) - l).squaredNorm() + (rig.ProjectRight(x) - r).squaredNorm()));
}

}  // namespace

TriangulatedPoint Triangulate(const StereoRig& rig, const Eigen::Vector2d& left_px, const Eigen::Vector2d& right_px,
                              bool refine) {
  TriangulatedPoint out;
  const Eigen::Vector2d a = rig.left.Normalise(left_px);
  const Eigen::Vector2d b = rig.right.Normalise(right_px);
  // DLT with P_left = [I | 0], P_right = [R | t] on normalised coordinates.
  Eigen::Matrix<double, 3, 4> pl = Eigen::Matrix<double, 3, 4>::Zero();
  pl.leftCols<3>().setIdentity();
  Eigen::Matrix<double, 3, 4> pr;
  pr.leftCols<3>() = rig.r;
  pr.col(3) = rig.t;
  Eigen::Matrix4d m;
  m.row(0) = a.x() * pl.row(2) - pl.row(0);
  m.row(1) = a.y() * pl.row(2) - pl.row(1);
  m.row(2) = b.x() * pr.row(2) - pr.row(0);
  m.row(3) = b.y() * pr.row(2) - pr.row(1);
  const Eigen::JacobiSVD<Eigen::Matrix4d> svd(m, Eigen::ComputeFullV);
  const Eigen::Vector4d h = svd.matrixV().col(3);
  if (std::abs(h[3]) < 1e-12) return out;  // at infinity: parallel rays
  Eigen::Vector3d x = h.head<3>() / h[3];
  // Parallax check: the angle between the two rays must not be tiny.
  const Eigen::Vector3d ray_l = Eigen::Vector3d(a.x(), a.y(), 1.0).normalized();
  const Eigen::Vector3d ray_r = (rig.r.transpose() * Eigen::Vector3d(b.x(), b.y(), 1.0)).normalized();
  if (ray_l.cross(ray_r).norm() < 1e-6) return out;
  if (x.z() <= 0.0 || rig.RightFromWorld(x).z() <= 0.0) return out;

  if (refine) {
    // Gauss–Newton on the 4 pixel residuals (central-difference Jacobian: 3 unknowns).
    for (int it = 0; it < 6; ++it) {
      Eigen::Vector4d res;
      res << rig.ProjectLeft(x) - left_px, rig.ProjectRight(x) - right_px;
      Eigen::Matrix<double, 4, 3> jac;
      const double h_step = 1e-4 * std::max(1.0, x.norm() * 1e-3);
      for (int k = 0; k < 3; ++k) {
        Eigen::Vector3d hi = x, lo = x;
        hi[k] += h_step;
        lo[k] -= h_step;
        Eigen::Vector4d rh, rl;
        rh << rig.ProjectLeft(hi) - left_px, rig.ProjectRight(hi) - right_px;
        rl << rig.ProjectLeft(lo) - left_px, rig.ProjectRight(lo) - right_px;
        jac.col(k) = (rh - rl) / (2.0 * h_step);
      }
      const Eigen::Vector3d step = (jac.transpose() * jac).ldlt().solve(-jac.transpose() * res);
      if (!step.allFinite()) break;
      x += step;
      if (step.norm() < 1e-9) break;
    }
  }
  out.point_in_world = x;
  out.reprojection_px = ReprojectionRms(rig, x, left_px, right_px);
  out.valid = x.allFinite() && x.z() > 0.0;
  return out;
}

}  // namespace facecap
