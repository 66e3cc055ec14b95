#include "framework/algorithms/linear_assignment.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "framework/core/check.h"

namespace ccgs::algorithms {
namespace {

// Shortest augmenting path Hungarian for n <= m (n rows, m columns), potentials u (rows), v (cols).
// a(i, j) gives the cost of row i, column j (0-based).
template <typename CostFn>
std::vector<int> SolveTall(int n, int m, const CostFn& a) {
  const double kInf = std::numeric_limits<double>::infinity();
  std::vector<double> u(n + 1, 0.0), v(m + 1, 0.0);
  std::vector<int> p(m + 1, 0), way(m + 1, 0);  // p[j]: row (1-based) assigned to column j
  std::vector<double> minv(m + 1);
  std::vector<char> used(m + 1);
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::fill(minv.begin(), minv.end(), kInf);
    std::fill(used.begin(), used.end(), 0);
    do {
      used[j0] = 1;
      const int i0 = p[j0];
      double delta = kInf;
      int j1 = 0;
      for (int j = 1; j <= m; ++j) {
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
      for (int j = 0; j <= m; ++j) {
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
  std::vector<int> row_to_col(n, kUnassigned);
  for (int j = 1; j <= m; ++j) {
    if (p[j] != 0) row_to_col[p[j] - 1] = j - 1;
  }
  return row_to_col;
}

}  // namespace

std::vector<int> SolveAssignment(const std::vector<double>& cost, int rows, int cols) {
  CCGS_CHECK(rows >= 0 && cols >= 0, "SolveAssignment: negative size " << rows << "x" << cols);
  CCGS_CHECK(cost.size() == static_cast<std::size_t>(rows) * cols,
             "SolveAssignment: cost has " << cost.size() << " entries for a " << rows << "x" << cols
                                          << " matrix");
  for (double c : cost) CCGS_CHECK(std::isfinite(c), "SolveAssignment: cost " << c << " is not finite");
  if (rows == 0 || cols == 0) return std::vector<int>(rows, kUnassigned);
  if (rows <= cols) {
    return SolveTall(rows, cols, [&](int r, int c) { return cost[static_cast<std::size_t>(r) * cols + c]; });
  }
  // More rows than columns: solve the transpose, then invert the mapping.
  const std::vector<int> col_to_row =
      SolveTall(cols, rows, [&](int c, int r) { return cost[static_cast<std::size_t>(r) * cols + c]; });
  std::vector<int> row_to_col(rows, kUnassigned);
  for (int c = 0; c < cols; ++c) {
    if (col_to_row[c] != kUnassigned) row_to_col[col_to_row[c]] = c;
  }
  return row_to_col;
}

std::vector<int> SolvePartialAssignment(const std::vector<double>& cost, int rows, int cols,
                                        double max_cost) {
  CCGS_CHECK(rows >= 0 && cols >= 0, "SolvePartialAssignment: negative size " << rows << "x" << cols);
  CCGS_CHECK(cost.size() == static_cast<std::size_t>(rows) * cols,
             "SolvePartialAssignment: cost has " << cost.size() << " entries for a " << rows << "x"
                                                 << cols << " matrix");
  std::vector<int> row_to_col(rows, kUnassigned);
  // Only rows and columns with at least one allowed pair take part.
  std::vector<int> live_rows, live_cols, col_index(cols, -1);
  for (int r = 0; r < rows; ++r) {
    bool any = false;
    for (int c = 0; c < cols; ++c) {
      const double value = cost[static_cast<std::size_t>(r) * cols + c];
      CCGS_CHECK(std::isfinite(value), "SolvePartialAssignment: cost " << value << " is not finite");
      if (value <= max_cost) {
        any = true;
        if (col_index[c] < 0) {
          col_index[c] = static_cast<int>(live_cols.size());
          live_cols.push_back(c);
        }
      }
    }
    if (any) live_rows.push_back(r);
  }
  const int nr = static_cast<int>(live_rows.size());
  const int nc = static_cast<int>(live_cols.size());
  if (nr == 0) return row_to_col;
  // Square (nr + nc) problem: allowed pairs top-left, forbidden ones dearer than leaving both ends
  // out; each row may instead take its own "unmatched" column at max_cost / 2 and each column its
  // own "unmatched" row likewise, so a pair is kept exactly when it beats leaving both out.
  const int n = nr + nc;
  const double forbidden = 4.0 * std::abs(max_cost) + 1.0;
  const double half = 0.5 * max_cost;
  std::vector<double> big(static_cast<std::size_t>(n) * n, forbidden);
  for (int i = 0; i < nr; ++i) {
    for (int k = 0; k < nc; ++k) {
      const double value = cost[static_cast<std::size_t>(live_rows[i]) * cols + live_cols[k]];
      if (value <= max_cost) big[static_cast<std::size_t>(i) * n + k] = value;
    }
    big[static_cast<std::size_t>(i) * n + nc + i] = half;  // row left out
  }
  for (int k = 0; k < nc; ++k) {
    big[static_cast<std::size_t>(nr + k) * n + k] = half;  // column left out
    for (int i = 0; i < nr; ++i) big[static_cast<std::size_t>(nr + k) * n + nc + i] = 0.0;
  }
  const std::vector<int> full =
      SolveTall(n, n, [&](int r, int c) { return big[static_cast<std::size_t>(r) * n + c]; });
  for (int i = 0; i < nr; ++i) {
    const int k = full[i];
    if (k >= 0 && k < nc &&
        cost[static_cast<std::size_t>(live_rows[i]) * cols + live_cols[k]] <= max_cost) {
      row_to_col[live_rows[i]] = live_cols[k];
    }
  }
  return row_to_col;
}

}  // namespace ccgs::algorithms
