#include "geometry/se2.h"

#include <gtest/gtest.h>

namespace sgdrive {
namespace {

void expect_vec(Vec2 actual, Vec2 expected) {
  EXPECT_NEAR(actual.x, expected.x, 1e-12);
  EXPECT_NEAR(actual.y, expected.y, 1e-12);
}

void expect_pose(const SE2& actual, const SE2& expected) {
  EXPECT_NEAR(actual.x, expected.x, 1e-12);
  EXPECT_NEAR(actual.y, expected.y, 1e-12);
  EXPECT_NEAR(wrap_angle(actual.heading - expected.heading), 0.0, 1e-12);
}

TEST(Se2, WrapAngle) {
  EXPECT_NEAR(wrap_angle(3 * M_PI / 2), -M_PI / 2, 1e-12);
  EXPECT_NEAR(wrap_angle(-3 * M_PI / 2), M_PI / 2, 1e-12);
  EXPECT_NEAR(wrap_angle(7.0), 7.0 - 2 * M_PI, 1e-12);
  EXPECT_NEAR(wrap_angle(-0.25), -0.25, 1e-15);
  EXPECT_NEAR(std::abs(wrap_angle(M_PI)), M_PI, 1e-12);
  EXPECT_NEAR(wrap_angle(4 * M_PI + 0.5), 0.5, 1e-12);
}

TEST(Se2, VectorOperations) {
  Vec2 a{3, 4};
  EXPECT_DOUBLE_EQ(a.norm(), 5.0);
  expect_vec(a.normalized(), {0.6, 0.8});
  expect_vec(Vec2{}.normalized(), {0, 0});
  expect_vec(a.perp(), {-4, 3});
  expect_vec(a.rotated(M_PI / 2), {-4, 3});
  EXPECT_DOUBLE_EQ(dot(a, {1, 2}), 11.0);
  EXPECT_DOUBLE_EQ(cross({1, 0}, {0, 1}), 1.0);  // counter-clockwise is positive
  EXPECT_DOUBLE_EQ(distance({1, 1}, {4, 5}), 5.0);
  expect_vec(unit(M_PI), {-1, 0});
}

TEST(Se2, ApplyAndToLocal) {
  SE2 pose(1, 2, M_PI / 2);
  expect_vec(pose.apply({1, 0}), {1, 3});   // forward is +y
  expect_vec(pose.apply({0, 1}), {0, 2});   // left is -x
  expect_vec(pose.to_local(Vec2{1, 3}), {1, 0});
  expect_vec(pose.to_local(Vec2{0, 2}), {0, 1});
  expect_vec(pose.forward(), {0, 1});
  expect_vec(pose.left(), {-1, 0});
}

TEST(Se2, ComposeAndInverse) {
  SE2 a(1, 2, M_PI / 2), b(3, 0, M_PI / 2);
  // b's origin 3 m ahead of a (along +y), headings add up to pi.
  expect_pose(a * b, SE2(1, 5, M_PI));
  // Inverse: -R(-pi/2) (1, 2) = -(2, -1).
  expect_pose(a.inverse(), SE2(-2, 1, -M_PI / 2));
  expect_pose(a * a.inverse(), SE2(0, 0, 0));
  expect_pose(a.inverse() * a, SE2(0, 0, 0));
  expect_pose(a.to_local(a * b), b);
  SE2 c(-4, 0.5, -2.5);
  expect_pose(c.to_local(a), c.inverse() * a);
  // Headings stay wrapped.
  SE2 turned = SE2(0, 0, 3.0) * SE2(0, 0, 3.0);
  EXPECT_NEAR(turned.heading, 6.0 - 2 * M_PI, 1e-12);
}

}  // namespace
}  // namespace sgdrive
