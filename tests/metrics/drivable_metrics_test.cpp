// Per-step PDM geometry (docs/reference/navsim.md §3.3, §4), DAC and DDC (§5) on the hand-built road of
// pdm_test_road.h; expected values worked out by hand from docs/reference/navsim.md.
#include "metrics/drivable_metrics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "pdm_test_road.h"

namespace sgdrive {
namespace {

using pdm_test::drive;
using pdm_test::road_cache;

PdmStep step_at(const MetricCache& cache, double x, double y, double heading = 0) {
  EgoState state;
  state.x = x, state.y = y, state.heading = heading;
  return std::move(pdm_geometry({state}, cache).steps[0]);
}

void expect_point(Vec2 actual, double x, double y) {
  EXPECT_NEAR(actual.x, x, 1e-9);
  EXPECT_NEAR(actual.y, y, 1e-9);
}

// --- geometry ------------------------------------------------------------------------------------

TEST(PdmGeometry, FootprintCornersFollowNavsimOrder) {
  MetricCache cache = road_cache({});
  // Rear axle (10, -2) heading +x: front 4.049 m ahead, rear 1.127 m behind, 1.1485 m each side.
  PdmStep step = step_at(cache, 10, -2);
  expect_point(step.corners[0], 14.049, -0.8515);  // FL
  expect_point(step.corners[1], 8.873, -0.8515);   // RL
  expect_point(step.corners[2], 8.873, -3.1485);   // RR
  expect_point(step.corners[3], 14.049, -3.1485);  // FR
  expect_point(step.center, 11.461, -2);
  EXPECT_NEAR(Geometry::quad(step.corners).area(), 5.176 * 2.297, 1e-9);
  // Heading +y: the front left corner is 4.049 m up and 1.1485 m to the left (−x).
  PdmStep turned = step_at(cache, 0, 0, M_PI / 2);
  expect_point(turned.corners[0], -1.1485, 4.049);
  expect_point(turned.corners[2], 1.1485, -1.127);
}

TEST(PdmGeometry, RelativeAngleAheadBehindAndCoincident) {
  SE2 pose(0, 0, 0);
  EXPECT_TRUE(is_ahead(pose, {10, 5}));    // 26.6°
  EXPECT_FALSE(is_ahead(pose, {10, 6}));   // 31.0°
  EXPECT_TRUE(is_behind(pose, {-10, 5}));  // 153.4°
  EXPECT_FALSE(is_behind(pose, {-10, 6})); // 149.0°
  EXPECT_TRUE(std::isnan(relative_angle(pose, {0, 0})));
  EXPECT_FALSE(is_ahead(pose, {0, 0}));
  EXPECT_FALSE(is_behind(pose, {0, 0}));
}

TEST(PdmGeometry, OneLaneOfTheRouteRaisesNoFlag) {
  PdmStep step = step_at(road_cache({}), 10, -2);  // corners y = -3.1485 .. -0.8515, in lane 11
  EXPECT_FALSE(step.multiple_lanes);
  EXPECT_FALSE(step.non_drivable);
  EXPECT_FALSE(step.oncoming);
  EXPECT_FALSE(step.in_intersection);
}

TEST(PdmGeometry, StraddlingTwoLanesIsMultipleLanes) {
  PdmStep step = step_at(road_cache({}), 10, 0);  // left corners in lane 12, right ones in lane 11
  EXPECT_TRUE(step.multiple_lanes);
  EXPECT_FALSE(step.non_drivable);
  EXPECT_TRUE(step.oncoming);  // the centre (11.461, 0) lies on the lanes' shared edge: strict test
}

TEST(PdmGeometry, CentreInTheOncomingLane) {
  PdmStep step = step_at(road_cache({}), 10, 6);  // all corners inside lane 21
  EXPECT_TRUE(step.oncoming);
  EXPECT_FALSE(step.multiple_lanes);
  EXPECT_FALSE(step.non_drivable);
}

TEST(PdmGeometry, CornersMayBeCoveredByDifferentDrivablePolygons) {
  MetricCache cache = road_cache({});
  // Rear axle at x = 199: the rear corners lie on the roadblock, the front ones (x = 203.049) on
  // the intersection; no single polygon covers the footprint, yet it is all drivable.
  PdmStep crossing = step_at(cache, 199, -2);
  EXPECT_FALSE(crossing.non_drivable);
  EXPECT_FALSE(crossing.in_intersection);  // the rear axle is still on the road
  PdmStep inside = step_at(cache, 210, -2);
  EXPECT_TRUE(inside.in_intersection);
  EXPECT_FALSE(inside.non_drivable);
  EXPECT_FALSE(inside.multiple_lanes);  // no lane polygon at all
  EXPECT_TRUE(inside.oncoming);         // the centre is on no route lane
}

TEST(PdmGeometry, RejectsNonFinitePose) {
  EgoState state;
  state.x = NAN;
  EXPECT_THROW(pdm_geometry({state}, road_cache({})), Error);
}

// --- DAC -----------------------------------------------------------------------------------------

TEST(DrivableAreaCompliance, DrivingAlongTheLaneComplies) {
  MetricCache cache = road_cache({});
  PdmGeometry geometry = pdm_geometry(drive({0, -2}, {10, 0}), cache);
  EXPECT_EQ(drivable_area_compliance(geometry), 1);
}

TEST(DrivableAreaCompliance, ACornerLeavingTheRoadFails) {
  MetricCache cache = road_cache({});
  // The rear axle drifts 0.05 m right per step; the right corners (y − 1.1485) cross the road
  // edge y = −4 once y < −2.8515: still inside at t = 17 (y = −2.85), outside at t = 18 (−2.9).
  PdmGeometry geometry = pdm_geometry(drive({0, -2}, {5, -0.5}), cache);
  EXPECT_FALSE(geometry.steps[17].non_drivable);
  EXPECT_TRUE(geometry.steps[18].non_drivable);
  EXPECT_EQ(drivable_area_compliance(geometry), 0);
}

// --- DDC -----------------------------------------------------------------------------------------

double ddc_driving_oncoming_at(double speed) {
  MetricCache cache = road_cache({});
  return driving_direction_compliance(pdm_geometry(drive({0, 6}, {speed, 0}), cache));
}

TEST(DrivingDirectionCompliance, ThresholdsOnTheDistanceWithinOneSecond) {
  // On the oncoming lane every step counts; a window holds 11 step lengths of speed · 0.1 s.
  EXPECT_EQ(ddc_driving_oncoming_at(1.5), 1);    // 1.65 m < 2 m
  EXPECT_EQ(ddc_driving_oncoming_at(3), 0.5);    // 3.3 m
  EXPECT_EQ(ddc_driving_oncoming_at(7), 0);      // 7.7 m ≥ 6 m
  EXPECT_EQ(ddc_driving_oncoming_at(1.9), 0.5);  // 11 × 0.19 = 2.09 m: the window is 11 samples
}

TEST(DrivingDirectionCompliance, OwnLaneNeverCounts) {
  MetricCache cache = road_cache({});
  EXPECT_EQ(driving_direction_compliance(pdm_geometry(drive({0, -2}, {20, 0}), cache)), 1);
}

TEST(DrivingDirectionCompliance, OnlyStepsOnTheOncomingLaneCount) {
  MetricCache cache = road_cache({});
  // Parked in lane 12 (y = 2) except at t = 20, on lane 21 (y = 6): ℓ_20 = 4 m counts, the 4 m
  // back at t = 21 do not (the centre is on the route again), so the largest window sum is 4 m.
  std::vector<EgoState> states = drive({0, 2}, {0, 0});
  states[20].y = 6;
  EXPECT_EQ(driving_direction_compliance(pdm_geometry(states, cache)), 0.5);
}

}  // namespace
}  // namespace sgdrive
