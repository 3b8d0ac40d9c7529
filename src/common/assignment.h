// Rectangular linear assignment (min-cost bipartite matching), the problem scipy's
// linear_sum_assignment solves: the agent head's Hungarian matcher (docs/reference/sgdrive.md §6.2) pairs 50
// predictions with the n ground-truth boxes of a sample.
#pragma once

#include <utility>
#include <vector>

namespace sgdrive {

// `cost` is row-major rows × cols. Every row is matched when rows <= cols, every column otherwise;
// the total cost of the min(rows, cols) matched (row, col) pairs is minimal. Pairs come sorted by
// row. Costs must be finite (NaN or infinity is an Error naming the entry); an empty side gives no
// pairs.
std::vector<std::pair<int, int>> linear_sum_assignment(const std::vector<double>& cost, int rows, int cols);

}  // namespace sgdrive
