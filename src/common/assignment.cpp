#include "common/assignment.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/error.h"

namespace sgdrive {
namespace {

// Shortest augmenting paths with row/column potentials (Kuhn–Munkres in the O(n²·m) form of
// Jonker–Volgenant / Crouse 2016), for n <= m: each row in turn is inserted by a Dijkstra-like
// search over reduced costs, so the matching stays optimal for the rows inserted so far.
// Returns, for each row, its column.
std::vector<int> assign_rows(const std::vector<double>& cost, int n, int m) {
  const double inf = std::numeric_limits<double>::infinity();
  // 1-based as in the textbook form: column 0 is the virtual start of every search.
  std::vector<double> u(n + 1, 0), v(m + 1, 0);
  std::vector<int> row_of_col(m + 1, 0), way(m + 1, 0);
  for (int i = 1; i <= n; ++i) {
    row_of_col[0] = i;
    int j0 = 0;
    std::vector<double> min_to(m + 1, inf);
    std::vector<char> used(m + 1, 0);
    do {
      used[j0] = 1;
      int i0 = row_of_col[j0], j1 = 0;
      double delta = inf;
      for (int j = 1; j <= m; ++j) {
        if (used[j]) continue;
        double reduced = cost[static_cast<size_t>(i0 - 1) * m + (j - 1)] - u[i0] - v[j];
        if (reduced < min_to[j]) {
          min_to[j] = reduced;
          way[j] = j0;
        }
        if (min_to[j] < delta) {
          delta = min_to[j];
          j1 = j;
        }
      }
      for (int j = 0; j <= m; ++j) {
        if (used[j]) {
          u[row_of_col[j]] += delta;
          v[j] -= delta;
        } else {
          min_to[j] -= delta;
        }
      }
      j0 = j1;
    } while (row_of_col[j0] != 0);
    do {  // flip the augmenting path back to its start
      int j1 = way[j0];
      row_of_col[j0] = row_of_col[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  std::vector<int> col_of_row(n, -1);
  for (int j = 1; j <= m; ++j)
    if (row_of_col[j] != 0) col_of_row[row_of_col[j] - 1] = j - 1;
  return col_of_row;
}

}  // namespace

std::vector<std::pair<int, int>> linear_sum_assignment(const std::vector<double>& cost, int rows, int cols) {
  require(rows >= 0 && cols >= 0 && cost.size() == static_cast<size_t>(rows) * cols,
          "linear_sum_assignment: cost has {} entries, expected {} x {}", cost.size(), rows, cols);
  for (size_t k = 0; k < cost.size(); ++k)
    require(std::isfinite(cost[k]), "linear_sum_assignment: cost[{}][{}] = {} is not finite", k / cols, k % cols,
            cost[k]);
  std::vector<std::pair<int, int>> pairs;
  if (rows == 0 || cols == 0) return pairs;
  if (rows <= cols) {
    std::vector<int> col_of_row = assign_rows(cost, rows, cols);
    for (int r = 0; r < rows; ++r) pairs.emplace_back(r, col_of_row[r]);
    return pairs;
  }
  // More rows than columns: solve the transpose (columns become rows), then sort by row.
  std::vector<double> transposed(cost.size());
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) transposed[static_cast<size_t>(c) * rows + r] = cost[static_cast<size_t>(r) * cols + c];
  std::vector<int> row_of_col = assign_rows(transposed, cols, rows);
  for (int c = 0; c < cols; ++c) pairs.emplace_back(row_of_col[c], c);
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

}  // namespace sgdrive
