#include "framework/algorithms/linear_assignment.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "framework/core/check.h"

namespace ccgs::algorithms {
namespace {

// Exhaustive minimum over all injective maps of the smaller side, for checking the solver.
double BruteForceCost(const std::vector<double>& cost, int rows, int cols) {
  const bool tall = rows <= cols;
  const int small = tall ? rows : cols, large = tall ? cols : rows;
  std::vector<int> perm(large);
  std::iota(perm.begin(), perm.end(), 0);
  double best = 1e300;
  do {
    double sum = 0;
    for (int i = 0; i < small; ++i) {
      sum += tall ? cost[i * cols + perm[i]] : cost[perm[i] * cols + i];
    }
    best = std::min(best, sum);
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

double CostOf(const std::vector<int>& match, const std::vector<double>& cost, int cols) {
  double sum = 0;
  for (std::size_t r = 0; r < match.size(); ++r) {
    if (match[r] != kUnassigned) sum += cost[r * cols + match[r]];
  }
  return sum;
}

TEST(LinearAssignment, MatchesBruteForceOnRandomRectangularMatrices) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uniform(0.0, 10.0);
  for (int trial = 0; trial < 60; ++trial) {
    const int rows = 1 + trial % 5, cols = 1 + (trial / 5) % 6;
    std::vector<double> cost(rows * cols);
    for (double& c : cost) c = uniform(rng);
    const std::vector<int> match = SolveAssignment(cost, rows, cols);
    ASSERT_EQ(match.size(), static_cast<std::size_t>(rows));
    std::vector<int> used(cols, 0);
    int assigned = 0;
    for (int c : match) {
      if (c == kUnassigned) continue;
      ASSERT_GE(c, 0);
      ASSERT_LT(c, cols);
      EXPECT_EQ(used[c]++, 0) << "column assigned twice";
      ++assigned;
    }
    EXPECT_EQ(assigned, std::min(rows, cols));
    EXPECT_NEAR(CostOf(match, cost, cols), BruteForceCost(cost, rows, cols), 1e-9)
        << rows << "x" << cols << " trial " << trial;
  }
}

TEST(LinearAssignment, PartialAssignmentLeavesExpensivePairsOut) {
  // Maximum cardinality would force r1-c2 and r2-c1 (0.85); with max_cost 0.5 the best is r1-c1
  // alone plus two unmatched ends (0.1 + 0.5).
  const std::vector<double> cost = {0.1, 0.4,   //
                                    0.45, 0.9};
  const std::vector<int> match = SolvePartialAssignment(cost, 2, 2, 0.5);
  EXPECT_EQ(match[0], 0);
  EXPECT_EQ(match[1], kUnassigned);
  // Every pair above the threshold: nothing matched.
  const std::vector<int> none = SolvePartialAssignment({0.8, 0.9, 0.7}, 1, 3, 0.5);
  EXPECT_EQ(none[0], kUnassigned);
}

TEST(LinearAssignment, PartialAssignmentEqualsFullWhenAllPairsCheap) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uniform(0.0, 0.2);
  const int rows = 4, cols = 5;
  std::vector<double> cost(rows * cols);
  for (double& c : cost) c = uniform(rng);
  const std::vector<int> partial = SolvePartialAssignment(cost, rows, cols, 1.0);
  EXPECT_NEAR(CostOf(partial, cost, cols), BruteForceCost(cost, rows, cols), 1e-9);
  for (int c : partial) EXPECT_NE(c, kUnassigned);
}

TEST(LinearAssignment, EmptyAndBadInput) {
  EXPECT_TRUE(SolveAssignment({}, 0, 3).empty());
  EXPECT_EQ(SolveAssignment({}, 2, 0), std::vector<int>(2, kUnassigned));
  EXPECT_THROW(SolveAssignment({1.0, 2.0}, 2, 2), ccgs::Error);
  EXPECT_THROW(SolveAssignment({1.0, std::nan("")}, 1, 2), ccgs::Error);
}

}  // namespace
}  // namespace ccgs::algorithms
