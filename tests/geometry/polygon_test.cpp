#include "geometry/polygon.h"

#include <gtest/gtest.h>

namespace sgdrive {
namespace {

const Ring kSquare = {{0, 0}, {4, 0}, {4, 4}, {0, 4}};                   // counter-clockwise
const Ring kClockwise = {{0, 0}, {0, 4}, {4, 4}, {4, 0}};
const Ring kL = {{0, 0}, {4, 0}, {4, 1}, {1, 1}, {1, 4}, {0, 4}};        // concave, area 7

TEST(Polygon, PointInRing) {
  EXPECT_TRUE(point_in_ring(kSquare, {1, 1}));
  EXPECT_TRUE(point_in_ring(kClockwise, {1, 1}));  // orientation does not matter
  EXPECT_FALSE(point_in_ring(kSquare, {5, 1}));
  EXPECT_FALSE(point_in_ring(kSquare, {-0.1, 2}));
  EXPECT_TRUE(point_in_ring(kL, {0.5, 3}));
  EXPECT_TRUE(point_in_ring(kL, {3, 0.5}));
  EXPECT_FALSE(point_in_ring(kL, {2, 2}));  // in the notch
  EXPECT_FALSE(point_in_ring(kL, {3, 3}));
}

TEST(Polygon, SignedArea) {
  EXPECT_DOUBLE_EQ(signed_area(kSquare), 16.0);
  EXPECT_DOUBLE_EQ(signed_area(kClockwise), -16.0);
  EXPECT_DOUBLE_EQ(signed_area(kL), 7.0);
  EXPECT_DOUBLE_EQ(signed_area({{0, 0}, {3, 0}, {0, 2}}), 3.0);
}

TEST(Polygon, DistanceToBoundary) {
  EXPECT_DOUBLE_EQ(distance_to_ring_boundary(kSquare, {1, 2}), 1.0);
  EXPECT_DOUBLE_EQ(distance_to_ring_boundary(kSquare, {6, 2}), 2.0);
  EXPECT_DOUBLE_EQ(distance_to_ring_boundary(kSquare, {7, 8}), 5.0);  // to the corner (4, 4)
  EXPECT_DOUBLE_EQ(distance_to_ring_boundary(kL, {2, 2}), 1.0);
}

TEST(Polygon, Bounds) {
  Bounds b = bounds_of(kL);
  EXPECT_EQ(b.min_x, 0);
  EXPECT_EQ(b.max_x, 4);
  EXPECT_EQ(b.max_y, 4);
  EXPECT_TRUE(b.valid());
  EXPECT_FALSE(Bounds{}.valid());
  EXPECT_TRUE(b.contains({4, 2}));  // closed
  EXPECT_FALSE(b.contains({4.1, 2}));
  EXPECT_TRUE(b.intersects(Bounds{4, 4, 5, 5}));  // touching corner
  EXPECT_FALSE(b.intersects(Bounds{4.1, 0, 5, 5}));
  EXPECT_FALSE(b.intersects(Bounds{}));

  Bounds merged;
  merged.extend(Bounds{});  // an empty Bounds adds nothing
  EXPECT_FALSE(merged.valid());
  merged.extend(b);
  merged.extend(Vec2{-2, 7});
  EXPECT_EQ(merged.min_x, -2);
  EXPECT_EQ(merged.min_y, 0);
  EXPECT_EQ(merged.max_y, 7);
}

}  // namespace
}  // namespace sgdrive
