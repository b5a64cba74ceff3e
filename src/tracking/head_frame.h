// The head frame (method.md §6; Woodward et al. 2017 §5.1, Eq. 4): removes rigid head motion so
// markers can be compared with their neutral positions.
//  - PaperHeadFrame: from the four anchors a1 forehead, a2 left outer eye, a3 below nose,
//    a4 right outer eye: r1 = (a2 − a4)/|a2 − a4|, r3 = normalise(r1 × (a3 − a1)), r2 = r3 × r1
//    (the paper's r2 = r1 × r3 would make R a reflection), origin = the anchors' mean.
//  - FitRigid (default): least-squares rigid fit (Kabsch/Horn with the reflection guard) of the
//    visible anchors to their neutral head-frame positions; any 3 non-collinear anchors do.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace facecap {

// world_from_head of the paper's frame.
Eigen::Isometry3d PaperHeadFrame(const Eigen::Vector3d& a1, const Eigen::Vector3d& a2,
                                 const Eigen::Vector3d& a3, const Eigen::Vector3d& a4);

struct RigidFit {
  Eigen::Isometry3d target_from_source = Eigen::Isometry3d::Identity();
  double rms = 0.0;   // residual after the fit (units of the points)
  int used = 0;
  bool valid = false;  // false with fewer than 3 usable points or (nearly) collinear ones
};

// Best rigid motion taking source columns onto target columns, over the columns with use[i]
// (all when `use` is empty) and finite values.
RigidFit FitRigid(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target,
                  const std::vector<bool>& use = {});

}  // namespace facecap
