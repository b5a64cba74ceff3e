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
Eigen::Isometry3d PaperHeadFrame(const Eigen::Vector3d& a1, const Eigen::Vector3d& a2, const Eigen::Vector3d& a3,
                                 const Eigen::Vector3d& a4);

struct RigidFit {
  Eigen::Isometry3d target_from_source = Eigen::Isometry3d::Identity();
  double rms = 0.0;  // residual after the fit (units of the points)
  int used = 0;
  bool valid = false;  // false with fewer than 3 usable points or (nearly) collinear ones
  int excluded = -1;   // FitRigidRobust: the column left out, or −1
};

// Best rigid motion taking source columns onto target columns, over the columns with use[i]
// (all when `use` is empty) and finite values.
RigidFit FitRigid(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, const std::vector<bool>& use = {});

// FitRigid that leaves out one point moving against the others. Anchors sit on skin, and an
// expression can move one: the default head's forehead sticker rises 7.8 mm in surprise, which
// tilts a least-squares head frame by 3° and moves the other markers by up to 5 mm in it. With
// four or more points, when a point's residual exceeds `outlier`, each point is left out in turn;
// the fit whose points agree best is kept if they agree within outlier / 2 (every residual) and
// the left-out point is off by more than `outlier`. Otherwise, and with three points, it is the
// plain fit. `outlier` ≤ 0 disables it. `keep_out`, the point left out of the last frame's fit,
// stays out while it is off by more than outlier / 2 (hysteresis: a point near the threshold
// would otherwise switch the frame between two fits from one frame to the next).
RigidFit FitRigidRobust(const Eigen::Matrix3Xd& source, const Eigen::Matrix3Xd& target, const std::vector<bool>& use,
                        double outlier, int keep_out = -1);

}  // namespace facecap
