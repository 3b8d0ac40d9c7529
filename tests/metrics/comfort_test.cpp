#include "metrics/comfort.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "common/error.h"

namespace sgdrive {
namespace {

// 41 states at 0.1 s whose heading and accelerations follow the given functions of time.
std::vector<EgoState> states(std::function<double(double)> heading,
                             std::function<double(double)> ax, double ay = 0) {
  std::vector<EgoState> out(41);
  for (int j = 0; j < 41; ++j) {
    const double t = j * 0.1;
    out[j].heading = heading(t);
    out[j].vx = 10;
    out[j].ax = ax(t);
    out[j].ay = ay;
    out[j].time_us = int64_t(j) * 100000;
  }
  return out;
}

auto constant(double v) { return [v](double) { return v; }; }

TEST(Comfort, ConstantSpeedStraightPasses) {
  const ComfortChecks c = comfort_checks(states(constant(0.3), constant(0)));
  EXPECT_TRUE(c.lon_acceleration && c.lat_acceleration && c.jerk_magnitude && c.lon_jerk &&
              c.yaw_acceleration && c.yaw_rate);
  EXPECT_EQ(c.score, 1.0);
}

TEST(Comfort, HardBrakeFailsLongitudinalAccelerationOnly) {
  const ComfortChecks c = comfort_checks(states(constant(0), constant(-6)));
  EXPECT_FALSE(c.lon_acceleration);
  EXPECT_TRUE(c.lat_acceleration && c.jerk_magnitude && c.lon_jerk && c.yaw_rate);
  EXPECT_EQ(c.score, 0.0);
}

TEST(Comfort, LateralAccelerationBound) {
  EXPECT_FALSE(comfort_checks(states(constant(0), constant(0), 5.0)).lat_acceleration);
  EXPECT_TRUE(comfort_checks(states(constant(0), constant(0), -4.8)).lat_acceleration);
}

TEST(Comfort, FastYawFailsYawRate) {
  const ComfortChecks c = comfort_checks(states([](double t) { return 1.2 * t; }, constant(0)));
  EXPECT_FALSE(c.yaw_rate);
  EXPECT_TRUE(c.yaw_acceleration);  // constant rate: no yaw acceleration
  EXPECT_EQ(c.score, 0.0);
  EXPECT_TRUE(comfort_checks(states([](double t) { return 0.9 * t; }, constant(0))).yaw_rate);
}

TEST(Comfort, YawAccelerationBound) {
  // heading = ½·α·t²: yaw acceleration α everywhere (window 5, poly 3 reproduces it exactly).
  auto turning = [](double alpha) { return [alpha](double t) { return 0.5 * alpha * t * t; }; };
  EXPECT_FALSE(comfort_checks(states(turning(2.0), constant(0))).yaw_acceleration);
  EXPECT_TRUE(comfort_checks(states(turning(0.2), constant(0))).yaw_acceleration);
}

TEST(Comfort, HeadingWrapAroundPiIsUnwrapped) {
  // 0.5 rad/s through ±π: raw headings jump by −2π, the unwrapped ones do not.
  const ComfortChecks c =
      comfort_checks(states([](double t) { return principal_value(3.0 + 0.5 * t); }, constant(0)));
  EXPECT_TRUE(c.yaw_rate && c.yaw_acceleration);
}

TEST(Comfort, UnwrapHeadings) {
  const std::vector<double> u = unwrap_headings({3.0, -3.0, -2.9, 3.0});
  EXPECT_DOUBLE_EQ(u[0], 3.0);
  EXPECT_DOUBLE_EQ(u[1], -3.0 + 2 * M_PI);
  EXPECT_DOUBLE_EQ(u[2], -2.9 + 2 * M_PI);
  EXPECT_DOUBLE_EQ(u[3], 3.0);  // back across: the turns cancel
}

TEST(Comfort, JerkChecks) {
  // ax = 0.1 + 5t: a longitudinal jerk of 5 m/s³, inside the magnitude bound (8.37) but
  // outside the longitudinal one (4.13); the half-sample shift of the window-8 smoothing
  // moves the interior by a constant and leaves the slope near 5.
  const ComfortChecks c = comfort_checks(states(constant(0), [](double t) { return 0.1 + 5 * t; }));
  EXPECT_FALSE(c.lon_jerk);
  EXPECT_TRUE(c.jerk_magnitude);
  const ComfortChecks gentle =
      comfort_checks(states(constant(0), [](double t) { return 0.1 + 0.5 * t; }));
  EXPECT_TRUE(gentle.lon_jerk && gentle.jerk_magnitude);
}

TEST(Comfort, StrictBoundsAfterRoundingToEightDecimals) {
  // Exactly at the bound fails (strict); within 5e-9 below it rounds onto the bound and fails;
  // 2e-8 below survives the rounding and passes.
  EXPECT_FALSE(comfort_checks(states(constant(0), constant(2.40))).lon_acceleration);
  EXPECT_FALSE(comfort_checks(states(constant(0), constant(-4.05))).lon_acceleration);
  EXPECT_FALSE(comfort_checks(states(constant(0), constant(2.40 - 4e-9))).lon_acceleration);
  EXPECT_TRUE(comfort_checks(states(constant(0), constant(2.40 - 2e-8))).lon_acceleration);
  EXPECT_TRUE(comfort_checks(states(constant(0), constant(-4.05 + 2e-8))).lon_acceleration);
}

TEST(Comfort, Round8) {
  EXPECT_DOUBLE_EQ(round8(0.1234567849), 0.12345678);
  EXPECT_DOUBLE_EQ(round8(-1.000000004), -1.0);
  EXPECT_DOUBLE_EQ(round8(2.399999996), 2.4);
}

TEST(Comfort, RejectsBadInput) {
  EXPECT_THROW(comfort_checks({}), Error);
  auto bad = states(constant(0), constant(0));
  bad[3].ax = NAN;
  EXPECT_THROW(comfort_checks(bad), Error);
}

}  // namespace
}  // namespace sgdrive
