#include "common/assignment.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "common/error.h"
#include "common/rng.h"

namespace sgdrive {
namespace {

// The minimum over every injective map of the smaller side into the larger: all k-permutations.
double brute_force_min(const std::vector<double>& cost, int rows, int cols) {
  bool by_row = rows <= cols;
  int small = by_row ? rows : cols, large = by_row ? cols : rows;
  std::vector<int> perm(large);
  std::iota(perm.begin(), perm.end(), 0);
  double best = std::numeric_limits<double>::infinity();
  do {  // every permutation of the large side; its first `small` entries are the images
    double total = 0;
    for (int k = 0; k < small; ++k)
      total += by_row ? cost[k * cols + perm[k]] : cost[perm[k] * cols + k];
    best = std::min(best, total);
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

void expect_valid_and_optimal(const std::vector<double>& cost, int rows, int cols) {
  auto pairs = linear_sum_assignment(cost, rows, cols);
  ASSERT_EQ(pairs.size(), static_cast<size_t>(std::min(rows, cols)));
  std::vector<char> row_used(rows, 0), col_used(cols, 0);
  double total = 0;
  for (size_t k = 0; k < pairs.size(); ++k) {
    auto [r, c] = pairs[k];
    ASSERT_TRUE(r >= 0 && r < rows && c >= 0 && c < cols);
    EXPECT_FALSE(row_used[r]++);
    EXPECT_FALSE(col_used[c]++);
    if (k > 0) {
      EXPECT_LT(pairs[k - 1].first, r);  // sorted by row
    }
    total += cost[r * cols + c];
  }
  EXPECT_NEAR(total, brute_force_min(cost, rows, cols), 1e-9) << rows << "x" << cols;
}

TEST(Assignment, HandWorkedSquareExample) {
  // scipy's documentation example: rows → cols 1, 0, 2 with cost 1 + 2 + 2 = 5.
  std::vector<double> cost{4, 1, 3, 2, 0, 5, 3, 2, 2};
  auto pairs = linear_sum_assignment(cost, 3, 3);
  EXPECT_EQ(pairs, (std::vector<std::pair<int, int>>{{0, 1}, {1, 0}, {2, 2}}));
}

TEST(Assignment, RectangularPicksTheCheapestColumnsAndRows) {
  // 1 row × 3 cols: the cheapest column.
  EXPECT_EQ(linear_sum_assignment({5, -1, 3}, 1, 3), (std::vector<std::pair<int, int>>{{0, 1}}));
  // 3 rows × 1 col: the cheapest row.
  EXPECT_EQ(linear_sum_assignment({5, -1, 3}, 3, 1), (std::vector<std::pair<int, int>>{{1, 0}}));
  EXPECT_TRUE(linear_sum_assignment({}, 0, 4).empty());
  EXPECT_TRUE(linear_sum_assignment({}, 3, 0).empty());
}

TEST(Assignment, MatchesBruteForceOnRandomMatricesWithTies) {
  Rng rng(7);
  for (int trial = 0; trial < 400; ++trial) {
    int rows = static_cast<int>(rng.integer(1, 6)), cols = static_cast<int>(rng.integer(1, 6));
    bool ties = trial % 2 == 0;  // small integer costs: many equal optima
    std::vector<double> cost(rows * cols);
    for (double& c : cost) c = ties ? static_cast<double>(rng.integer(0, 3)) : rng.uniform(-10, 10);
    expect_valid_and_optimal(cost, rows, cols);
  }
}

TEST(Assignment, RejectsNonFiniteCostsAndBadShapes) {
  double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  try {
    linear_sum_assignment({0, 1, nan, 2}, 2, 2);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cost[1][0]"), std::string::npos) << e.what();
  }
  EXPECT_THROW(linear_sum_assignment({0, inf}, 1, 2), Error);
  EXPECT_THROW(linear_sum_assignment({0, 1, 2}, 2, 2), Error);
}

}  // namespace
}  // namespace sgdrive
