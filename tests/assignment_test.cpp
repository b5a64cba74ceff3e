// The minimum-cost assignment (tracking/assignment.h) against brute force over every permutation.
#include "tracking/assignment.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

namespace facecap {
namespace {

constexpr double kForbidden = 1e9;

// The cost the solver minimises: every row and column of the padded square is matched, a pair
// that is padding, forbidden or not finite costing kForbidden.
double PaddedCost(const Eigen::MatrixXd& cost, int row, int col) {
  if (row >= cost.rows() || col >= cost.cols()) return kForbidden;
  const double c = cost(row, col);
  return std::isfinite(c) ? std::min(c, kForbidden) : kForbidden;
}

double BruteForce(const Eigen::MatrixXd& cost) {
  const int n = static_cast<int>(std::max(cost.rows(), cost.cols()));
  std::vector<int> perm(static_cast<size_t>(n));
  std::iota(perm.begin(), perm.end(), 0);
  double best = std::numeric_limits<double>::infinity();
  do {
    double total = 0.0;
    for (int i = 0; i < n; ++i) total += PaddedCost(cost, i, perm[static_cast<size_t>(i)]);
    best = std::min(best, total);
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

// The solver's total on the same padded square, after checking that what it returned is an
// assignment: each column at most once, no forbidden pair.
double SolvedCost(const Eigen::MatrixXd& cost, const std::vector<int>& result) {
  EXPECT_EQ(result.size(), static_cast<size_t>(cost.rows()));
  std::vector<bool> taken(static_cast<size_t>(cost.cols()), false);
  int assigned = 0;
  double total = 0.0;
  for (size_t i = 0; i < result.size(); ++i) {
    const int c = result[i];
    if (c < 0) continue;
    EXPECT_LT(c, cost.cols());
    EXPECT_FALSE(taken[static_cast<size_t>(c)]) << "column " << c << " assigned twice";
    taken[static_cast<size_t>(c)] = true;
    EXPECT_LT(cost(static_cast<Eigen::Index>(i), c), kForbidden) << "a forbidden pair was assigned";
    total += cost(static_cast<Eigen::Index>(i), c);
    ++assigned;
  }
  const int n = static_cast<int>(std::max(cost.rows(), cost.cols()));
  return total + kForbidden * (n - assigned);
}

TEST(Assignment, MatchesBruteForceOnRandomCosts) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> size(1, 7);
  std::uniform_real_distribution<double> value(0.0, 30.0), chance(0.0, 1.0);
  for (int trial = 0; trial < 400; ++trial) {
    const int rows = size(rng), cols = size(rng);
    Eigen::MatrixXd cost(rows, cols);
    for (int i = 0; i < rows; ++i) {
      for (int j = 0; j < cols; ++j) {
        const double u = chance(rng);
        // Distances, some forbidden (beyond a search radius), some equal (ties), a NaN now and then.
        cost(i, j) = u < 0.25 ? kForbidden : u < 0.3 ? 5.0 : u < 0.32 ? std::nan("") : value(rng);
      }
    }
    const std::vector<int> result = SolveAssignment(cost, kForbidden);
    EXPECT_NEAR(SolvedCost(cost, result), BruteForce(cost), 1e-6) << "trial " << trial << "\n" << cost;
  }
}

TEST(Assignment, DegenerateCosts) {
  EXPECT_TRUE(SolveAssignment(Eigen::MatrixXd(0, 3)).empty());
  EXPECT_EQ(SolveAssignment(Eigen::MatrixXd(2, 0)), std::vector<int>({-1, -1}));
  EXPECT_EQ(SolveAssignment(Eigen::MatrixXd::Constant(3, 2, kForbidden), kForbidden), std::vector<int>({-1, -1, -1}));
  const Eigen::MatrixXd infinite = Eigen::MatrixXd::Constant(2, 2, std::numeric_limits<double>::infinity());
  EXPECT_EQ(SolveAssignment(infinite, kForbidden), std::vector<int>({-1, -1}));
  // One marker, two candidates: the nearer; two markers wanting one candidate: the nearer gets it.
  Eigen::MatrixXd one(1, 2);
  one << 4.0, 1.5;
  EXPECT_EQ(SolveAssignment(one), std::vector<int>({1}));
  Eigen::MatrixXd two(2, 1);
  two << 3.0, 2.0;
  EXPECT_EQ(SolveAssignment(two), std::vector<int>({-1, 0}));
  // The greedy choice is not the optimum: row 0's nearest (column 0) would cost row 1 dearly.
  Eigen::MatrixXd trap(2, 2);
  trap << 1.0, 2.0, 1.5, 10.0;
  EXPECT_EQ(SolveAssignment(trap), std::vector<int>({1, 0}));
}

}  // namespace
}  // namespace facecap
