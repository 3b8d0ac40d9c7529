#include "geometry/box.h"

#include <gtest/gtest.h>

#include "common/rng.h"
#include "geometry/geos.h"

namespace sgdrive {
namespace {

void expect_corners(const OrientedBox& box, const std::array<Vec2, 4>& expected) {
  auto corners = box.corners();
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(corners[i].x, expected[i].x, 1e-12) << "corner " << i;
    EXPECT_NEAR(corners[i].y, expected[i].y, 1e-12) << "corner " << i;
  }
}

TEST(Box, CornersFollowNavsimOrder) {
  // FL, RL, RR, FR (docs/reference/navsim.md §3.3).
  expect_corners({SE2(0, 0, 0), 4, 2}, {{{2, 1}, {-2, 1}, {-2, -1}, {2, -1}}});
  // Heading +y: front is +y, left is -x.
  expect_corners({SE2(0, 0, M_PI / 2), 4, 2}, {{{-1, 2}, {-1, -2}, {1, -2}, {1, 2}}});
  expect_corners({SE2(10, -5, M_PI), 4, 2}, {{{8, -6}, {12, -6}, {12, -4}, {8, -4}}});
  // Heading 45 degrees, length 2 sqrt 2, width sqrt 2: half-extents (1, 1) ahead, (-0.5, 0.5) left.
  expect_corners({SE2(1, 1, M_PI / 4), 2 * std::sqrt(2.0), std::sqrt(2.0)},
                 {{{1.5, 2.5}, {-0.5, 0.5}, {0.5, -0.5}, {2.5, 1.5}}});
}

TEST(Box, ContainsIncludesTheBoundary) {
  OrientedBox box{SE2(0, 0, M_PI / 2), 4, 2};
  EXPECT_TRUE(box.contains({0, 0}));
  EXPECT_TRUE(box.contains({0.9, 1.9}));
  EXPECT_TRUE(box.contains({1, 2}));  // a corner
  EXPECT_FALSE(box.contains({1.1, 0}));
  EXPECT_FALSE(box.contains({0, 2.1}));
}

TEST(Box, Overlaps) {
  OrientedBox a{SE2(0, 0, 0), 4, 2};
  EXPECT_TRUE(a.overlaps({SE2(4, 0, 0), 4, 2}));      // touching along x = 2
  EXPECT_TRUE(a.overlaps({SE2(4, 2, 0), 4, 2}));      // touching at the corner (2, 1)
  EXPECT_FALSE(a.overlaps({SE2(4.01, 0, 0), 4, 2}));
  EXPECT_TRUE(a.overlaps({SE2(1, 0.5, 0), 1, 1}));    // inside
  // A 2 x 2 square at 45 degrees reaches sqrt 2 along x: its left corner at 3.4 - 1.414 < 2.
  EXPECT_TRUE(a.overlaps({SE2(3.4, 0, M_PI / 4), 2, 2}));
  EXPECT_FALSE(a.overlaps({SE2(3.5, 0, M_PI / 4), 2, 2}));
  // Bounding boxes overlap, but the diagonal edge x + y = 3.386 passes beyond a's corner (2, 1)
  // (x + y = 3): only the rotated box's own axis separates them.
  EXPECT_FALSE(a.overlaps({SE2(2.9, 1.9, M_PI / 4), 2, 2}));
  EXPECT_TRUE(a.overlaps({SE2(2.4, 1.4, M_PI / 4), 2, 2}));
}

TEST(Box, OverlapsAgreesWithGeos) {
  Rng rng(21);
  int overlapping = 0;
  for (int i = 0; i < 500; ++i) {
    auto random_box = [&] {
      return OrientedBox{SE2(rng.uniform(0, 10), rng.uniform(0, 10), rng.uniform(-M_PI, M_PI)),
                         rng.uniform(0.5, 5), rng.uniform(0.5, 3)};
    };
    OrientedBox a = random_box(), b = random_box();
    bool expected = Geometry::from_box(a).intersects(Geometry::from_box(b));
    overlapping += expected;
    EXPECT_EQ(a.overlaps(b), expected) << "pair " << i;
  }
  EXPECT_GT(overlapping, 20);
  EXPECT_LT(overlapping, 480);
}

}  // namespace
}  // namespace sgdrive
