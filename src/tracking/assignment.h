// Minimum-cost assignment (the Hungarian / Kuhn–Munkres method, O(n³)), for matching markers to
// candidates. Written by hand: neither OpenCV nor Eigen exposes one. Rectangular costs are
// padded; pairs with cost ≥ `forbidden`, or not finite, are never assigned.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace facecap {

// Returns, for each row, the column assigned to it or −1.
std::vector<int> SolveAssignment(const Eigen::MatrixXd& cost, double forbidden = 1e9);

}  // namespace facecap
