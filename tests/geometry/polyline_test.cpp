#include "geometry/polyline.h"

#include <gtest/gtest.h>

#include "common/error.h"

namespace sgdrive {
namespace {

// (0,0) -> (4,0) -> (4,3): 4 m east, then 3 m north.
Polyline l_shape() { return Polyline({{0, 0}, {4, 0}, {4, 3}}); }

void expect_points(const Polyline& line, const std::vector<Vec2>& expected) {
  ASSERT_EQ(line.size(), expected.size());
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_NEAR(line.points()[i].x, expected[i].x, 1e-12) << "point " << i;
    EXPECT_NEAR(line.points()[i].y, expected[i].y, 1e-12) << "point " << i;
  }
}

TEST(Polyline, ArcLength) {
  Polyline line = l_shape();
  EXPECT_DOUBLE_EQ(line.length(), 7.0);
  EXPECT_EQ(line.arc_lengths(), (std::vector<double>{0, 4, 7}));
  EXPECT_DOUBLE_EQ(Polyline().length(), 0.0);
  EXPECT_DOUBLE_EQ(Polyline({{1, 1}}).length(), 0.0);
}

TEST(Polyline, PointAndHeadingAt) {
  Polyline line = l_shape();
  Vec2 p = line.point_at(2);
  EXPECT_DOUBLE_EQ(p.x, 2);
  EXPECT_DOUBLE_EQ(p.y, 0);
  p = line.point_at(5);
  EXPECT_DOUBLE_EQ(p.x, 4);
  EXPECT_DOUBLE_EQ(p.y, 1);
  p = line.point_at(-1);  // clamped
  EXPECT_DOUBLE_EQ(p.x, 0);
  p = line.point_at(10);
  EXPECT_DOUBLE_EQ(p.y, 3);
  EXPECT_DOUBLE_EQ(line.heading_at(2), 0.0);
  EXPECT_DOUBLE_EQ(line.heading_at(5), M_PI / 2);
  EXPECT_DOUBLE_EQ(line.heading_at(4), M_PI / 2);  // a joint belongs to the segment it starts
  EXPECT_DOUBLE_EQ(line.heading_at(100), M_PI / 2);
  SE2 pose = line.pose_at(5);
  EXPECT_DOUBLE_EQ(pose.y, 1);
  EXPECT_DOUBLE_EQ(pose.heading, M_PI / 2);
  EXPECT_THROW(Polyline().point_at(0), Error);
}

TEST(Polyline, HeadingSkipsDuplicatedVertices) {
  Polyline line({{0, 0}, {1, 0}, {1, 0}, {1, 1}});
  EXPECT_DOUBLE_EQ(line.heading_at(0.5), 0.0);
  EXPECT_DOUBLE_EQ(line.heading_at(1.5), M_PI / 2);
  Polyline ends_doubled({{0, 0}, {0, 2}, {0, 2}});
  EXPECT_DOUBLE_EQ(ends_doubled.heading_at(2), M_PI / 2);
}

TEST(Polyline, ProjectGivesArcLengthAndSignedOffset) {
  Polyline line = l_shape();
  PolylineProjection left = line.project({2, 1});
  EXPECT_DOUBLE_EQ(left.s, 2);
  EXPECT_DOUBLE_EQ(left.distance, 1);
  EXPECT_DOUBLE_EQ(left.lateral, 1);  // left of travel is positive
  EXPECT_EQ(left.segment, 0u);
  EXPECT_DOUBLE_EQ(left.point.x, 2);

  PolylineProjection right = line.project({2, -1});
  EXPECT_DOUBLE_EQ(right.lateral, -1);

  PolylineProjection north = line.project({5, 2});  // east of the northbound leg: its right
  EXPECT_DOUBLE_EQ(north.s, 6);
  EXPECT_DOUBLE_EQ(north.distance, 1);
  EXPECT_DOUBLE_EQ(north.lateral, -1);
  EXPECT_EQ(north.segment, 1u);

  PolylineProjection corner = line.project({5, -1});  // nearest is the joint (4, 0)
  EXPECT_DOUBLE_EQ(corner.s, 4);
  EXPECT_DOUBLE_EQ(corner.distance, std::sqrt(2.0));

  PolylineProjection beyond = line.project({4, 10});
  EXPECT_DOUBLE_EQ(beyond.s, 7);
  EXPECT_DOUBLE_EQ(beyond.distance, 7);
}

TEST(Polyline, Slice) {
  Polyline line = l_shape();
  Polyline middle = line.slice(2, 5);
  expect_points(middle, {{2, 0}, {4, 0}, {4, 1}});
  EXPECT_DOUBLE_EQ(middle.length(), 3);
  expect_points(line.slice(-5, 100), {{0, 0}, {4, 0}, {4, 3}});
  EXPECT_DOUBLE_EQ(line.slice(5, 2).length(), 0);  // an inverted range is empty
}

TEST(Polyline, OffsetKeepsDistanceAtCorners) {
  Polyline line = l_shape();
  // The left side is the inside of the turn: the corner moves to (3, 1), 1 m from both legs.
  expect_points(line.offset(1), {{0, 1}, {3, 1}, {3, 3}});
  expect_points(line.offset(-1), {{0, -1}, {5, -1}, {5, 3}});
}

TEST(Polyline, Resampled) {
  Polyline line = l_shape();
  expect_points(line.resampled(2), {{0, 0}, {2, 0}, {4, 0}, {4, 2}, {4, 3}});
  expect_points(line.resampled(3.5), {{0, 0}, {3.5, 0}, {4, 3}});
  expect_points(line.resampled(10), {{0, 0}, {4, 3}});
  EXPECT_THROW(line.resampled(0), Error);
}

TEST(Polyline, Reversed) {
  Polyline back = l_shape().reversed();
  expect_points(back, {{4, 3}, {4, 0}, {0, 0}});
  EXPECT_DOUBLE_EQ(back.length(), 7);
  EXPECT_DOUBLE_EQ(back.heading_at(0), -M_PI / 2);
  EXPECT_DOUBLE_EQ(std::abs(back.heading_at(5)), M_PI);
}

}  // namespace
}  // namespace sgdrive
