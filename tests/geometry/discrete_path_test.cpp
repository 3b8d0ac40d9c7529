#include "geometry/discrete_path.h"

#include <gtest/gtest.h>

#include <cmath>

namespace sgdrive {
namespace {

// A 45° bend: (0, 0) -> (10, 0) -> (20, 10). nuPlan's vertex headings: 0, π/4, π/4.
DiscretePath bend() { return DiscretePath(discrete_states(Polyline({{0, 0}, {10, 0}, {20, 10}}))); }

TEST(DiscretePath, VertexHeadingsFollowTheChordToTheNextVertex) {
  const std::vector<SE2> s = bend().states();
  ASSERT_EQ(s.size(), 3u);
  EXPECT_DOUBLE_EQ(s[0].heading, 0);
  EXPECT_DOUBLE_EQ(s[1].heading, M_PI / 4);
  EXPECT_DOUBLE_EQ(s[2].heading, M_PI / 4);  // the last vertex repeats the one before
  EXPECT_DOUBLE_EQ(discrete_states(Polyline({{3, 4}}))[0].heading, 0);
}

TEST(DiscretePath, InterpolatesTheHeadingAlongTheSegment) {
  const DiscretePath path = bend();
  // Halfway along the first segment: position on the chord, heading halfway between the
  // vertices' 0 and π/4 (the segment's own direction would be 0).
  const SE2 mid = path.interpolate(5);
  EXPECT_DOUBLE_EQ(mid.x, 5);
  EXPECT_DOUBLE_EQ(mid.y, 0);
  EXPECT_NEAR(mid.heading, M_PI / 8, 1e-15);
  // Clipped to [1e-5, length].
  EXPECT_DOUBLE_EQ(path.interpolate(-3).x, 1e-5);
  const SE2 end = path.interpolate(1e9);
  EXPECT_NEAR(end.x, 20, 1e-12);
  EXPECT_NEAR(end.y, 10, 1e-12);
}

TEST(DiscretePath, HeadingsAreUnwrappedBeforeInterpolating) {
  // Headings 3.1 and −3.1 are 0.083 rad apart across ±π: halfway is π, not 0.
  const DiscretePath path({SE2(0, 0, 3.1), SE2(-10, 0, -3.1)});
  EXPECT_NEAR(std::abs(path.interpolate(5).heading), M_PI, 1e-12);
}

TEST(DiscretePath, AJointVertexKeptTwiceIsHarmless) {
  // Two lanes joined at (10, 0), the joint kept twice with each lane's heading.
  const DiscretePath path({SE2(0, 0, 0), SE2(10, 0, 0), SE2(10, 0, M_PI / 2), SE2(10, 10, M_PI / 2)});
  EXPECT_DOUBLE_EQ(path.length(), 20);
  const SE2 at_joint = path.interpolate(10);  // the first copy ends the interval holding s = 10
  EXPECT_DOUBLE_EQ(at_joint.heading, 0);
  const SE2 after = path.interpolate(15);
  EXPECT_DOUBLE_EQ(after.x, 10);
  EXPECT_DOUBLE_EQ(after.y, 5);
  EXPECT_NEAR(after.heading, M_PI / 2, 1e-15);
}

TEST(DiscretePath, ParallelMovesEachVertexAlongItsOwnNormal) {
  const DiscretePath left = bend().parallel(1);
  const std::vector<SE2>& s = left.states();
  const double r = std::sqrt(0.5);
  EXPECT_NEAR(s[0].x, 0, 1e-15);
  EXPECT_DOUBLE_EQ(s[0].y, 1);
  // The bend vertex moves along π/4 + π/2, not to the miter point (10 − tan(π/8), 1).
  EXPECT_NEAR(s[1].x, 10 - r, 1e-12);
  EXPECT_NEAR(s[1].y, r, 1e-12);
  EXPECT_NEAR(s[2].x, 20 - r, 1e-12);
  EXPECT_NEAR(s[2].y, 10 + r, 1e-12);
  EXPECT_DOUBLE_EQ(s[1].heading, M_PI / 4);  // headings are kept
  const std::vector<SE2>& right = bend().parallel(-1).states();
  EXPECT_NEAR(right[1].x, 10 + r, 1e-12);
  EXPECT_NEAR(right[1].y, -r, 1e-12);
}

TEST(DiscretePath, SubstringTakesTheVerticesInsideWhenThereAreTwo) {
  const DiscretePath path(discrete_states(Polyline({{0, 0}, {10, 0}, {20, 0}, {30, 0}})));
  // Vertices at 10 and 20 lie in [5, 25]: the ends are not interpolated.
  const std::vector<Vec2> inside = path.substring(5, 25);
  ASSERT_EQ(inside.size(), 2u);
  EXPECT_EQ(inside[0], Vec2(10, 0));
  EXPECT_EQ(inside[1], Vec2(20, 0));
  // One vertex inside: the exact sub-line, ends interpolated.
  const std::vector<Vec2> exact = path.substring(5, 15);
  ASSERT_EQ(exact.size(), 3u);
  EXPECT_EQ(exact[0], Vec2(5, 0));
  EXPECT_EQ(exact[2], Vec2(15, 0));
  // Clipped to the path; an empty interval is a single point.
  EXPECT_EQ(path.substring(25, 100).back(), Vec2(30, 0));
  EXPECT_EQ(path.substring(30, 100).size(), 1u);
}

}  // namespace
}  // namespace sgdrive
