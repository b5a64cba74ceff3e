#include "tracking/assignment.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace facecap {

std::vector<int> SolveAssignment(const Eigen::MatrixXd& cost_in, double forbidden) {
  const int rows = static_cast<int>(cost_in.rows()), cols = static_cast<int>(cost_in.cols());
  std::vector<int> result(static_cast<size_t>(rows), -1);
  if (rows == 0 || cols == 0) return result;
  const int n = std::max(rows, cols);
  // Square matrix; padding and forbidden pairs cost `forbidden` (they are dropped afterwards).
  Eigen::MatrixXd a = Eigen::MatrixXd::Constant(n, n, forbidden);
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) {
      const double c = cost_in(i, j);
      a(i, j) = std::isfinite(c) ? std::min(c, forbidden) : forbidden;  // NaN or ∞: never assigned
    }
  }
  // Potentials formulation (1-based arrays as in the classic description).
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(n + 1, 0.0), v(n + 1, 0.0);
  std::vector<int> p(n + 1, 0), way(n + 1, 0);
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::vector<double> minv(n + 1, inf);
    std::vector<bool> used(n + 1, false);
    do {
      used[j0] = true;
      const int i0 = p[j0];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= n; ++j) {
        if (used[j]) continue;
        const double cur = a(i0 - 1, j - 1) - u[i0] - v[j];
        if (cur < minv[j]) {
          minv[j] = cur;
          way[j] = j0;
        }
        if (minv[j] < delta) {
          delta = minv[j];
          j1 = j;
        }
      }
      for (int j = 0; j <= n; ++j) {
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const int j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  for (int j = 1; j <= n; ++j) {
    const int i = p[j] - 1, c = j - 1;
    if (i < rows && c < cols && cost_in(i, c) < forbidden) result[static_cast<size_t>(i)] = c;
  }
  return result;
}

}  // namespace facecap
