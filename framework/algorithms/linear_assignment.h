// The one rectangular linear-assignment (Hungarian) solver of the project: the mask metrics and
// both associators match masks with it. Costs are dense row-major matrices of any shape.
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

namespace ccgs::algorithms {

inline constexpr int kUnassigned = -1;

// Minimum-cost assignment of a rows x cols matrix (row-major, cost[r * cols + c]): every row of the
// smaller side is assigned to a distinct column (or the other way round when rows > cols). Returns,
// per row, its column or kUnassigned. Costs must be finite. O(min^2 * max).
std::vector<int> SolveAssignment(const std::vector<double>& cost, int rows, int cols);

// Partial matching: the minimum-cost assignment in which a pair whose cost exceeds max_cost is not
// allowed (it stays unmatched), so both a row and a column may be left out. Returns per row its
// column or kUnassigned.
std::vector<int> SolvePartialAssignment(const std::vector<double>& cost, int rows, int cols,
                                        double max_cost);

}  // namespace ccgs::algorithms
