// NC and TTC (docs/reference/navsim.md §5) on the hand-built road of pdm_test_road.h. The ego (heading +x) has
// its rear axle at x_t; its box spans x_t − 1.127 .. x_t + 4.049 and y ± 1.1485. Objects are
// 4.6 × 2 m unless said otherwise. Expected values are worked out by hand from docs/reference/navsim.md.
#include "metrics/collision_metrics.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "pdm_test_road.h"

namespace sgdrive {
namespace {

using pdm_test::drive;
using pdm_test::object;
using pdm_test::road_cache;

double nc(const std::vector<EgoState>& states, const MetricCache& cache) {
  return no_at_fault_collisions(states, pdm_geometry(states, cache), cache);
}
double ttc(const std::vector<EgoState>& states, const MetricCache& cache) {
  return time_to_collision_within_bound(states, pdm_geometry(states, cache), cache);
}

// --- NC ------------------------------------------------------------------------------------------

TEST(NoAtFaultCollisions, FreeRoad) {
  MetricCache cache = road_cache({object("far", AgentClass::vehicle, {150, -2})});
  EXPECT_EQ(nc(drive({0, -2}, {5, 0}), cache), 1);
}

TEST(NoAtFaultCollisions, StoppedEgoRearEndedIsNotAtFault) {
  // A car at 5 m/s from 12 m behind drives into (and through) the stopped ego from t = 18 on.
  MetricCache cache = road_cache({object("car", AgentClass::vehicle, {-12, -2}, {5, 0})});
  EXPECT_EQ(nc(drive({0, -2}, {0, 0}), cache), 1);
}

TEST(NoAtFaultCollisions, RearContactIsIgnoredAfterwards) {
  // Ego 5 m/s, a car 10 m/s from behind: first contact at t = 18 (car front 8.3 > ego rear
  // 7.873), centroid (6, −2) straight behind the rear axle (9, −2): ACTIVE_REAR. The car then
  // overtakes; at t = 30 its rear (15.7) is inside the ego's front bumper (19.049), an
  // ACTIVE_FRONT contact that must be skipped because the token is on the ignore list.
  MetricCache cache = road_cache({object("car", AgentClass::vehicle, {-12, -2}, {10, 0})});
  EXPECT_EQ(nc(drive({0, -2}, {5, 0}), cache), 1);
}

TEST(NoAtFaultCollisions, HittingAStoppedVehicleAheadIsAtFault) {
  // Car parked at x = 20 (rear 17.7); the ego front 0.5 t + 4.049 reaches it at t = 28.
  MetricCache cache = road_cache({object("parked", AgentClass::vehicle, {20, -2})});
  EXPECT_EQ(nc(drive({0, -2}, {5, 0}), cache), 0);
}

TEST(NoAtFaultCollisions, HittingAConeHalves) {
  MetricCache cache = road_cache({object("cone", AgentClass::traffic_cone, {20, -2}, {}, 0.5, 0.5)});
  EXPECT_EQ(nc(drive({0, -2}, {5, 0}), cache), 0.5);
}

TEST(NoAtFaultCollisions, AVehicleCountsMoreThanACone) {
  MetricCache cache = road_cache({object("cone", AgentClass::traffic_cone, {15, -2}, {}, 0.5, 0.5),
                                  object("parked", AgentClass::vehicle, {25, -2})});  // hit at t = 38
  EXPECT_EQ(nc(drive({0, -2}, {5, 0}), cache), 0);
}

TEST(NoAtFaultCollisions, RunningIntoASlowerCarIsActiveFront) {
  // A car at 2 m/s from x = 12: its rear 9.7 + 0.2 t meets the ego front 4.049 + 0.5 t at t = 19,
  // centroid ahead, front bumper inside it.
  MetricCache cache = road_cache({object("slow", AgentClass::vehicle, {12, -2}, {2, 0})});
  EXPECT_EQ(nc(drive({0, -2}, {5, 0}), cache), 0);
}

// A 4 × 2 m car alongside, centred on the ego box centre (x_t + 1.461), overlapping its side by
// 0.2 m, same speed: centroid at ~53° from the rear axle, front bumper (x_t + 4.049) clear of the
// car's front (x_t + 3.461): ACTIVE_LATERAL.
WorldObject alongside(double ego_y, double side) {
  double y = ego_y + side * (1.1485 + 1 - 0.2);
  return object("beside", AgentClass::vehicle, {1.461, y}, {5, 0}, 4, 2);
}

TEST(NoAtFaultCollisions, LateralContactInOneLaneIsNotAtFault) {
  MetricCache cache = road_cache({alongside(-2, +1)});
  std::vector<EgoState> states = drive({0, -2}, {5, 0});
  EXPECT_FALSE(pdm_geometry(states, cache).steps[0].multiple_lanes);
  EXPECT_EQ(nc(states, cache), 1);
}

TEST(NoAtFaultCollisions, LateralContactStraddlingTwoLanesIsAtFault) {
  MetricCache cache = road_cache({alongside(0, -1)});
  std::vector<EgoState> states = drive({0, 0}, {5, 0});
  EXPECT_TRUE(pdm_geometry(states, cache).steps[0].multiple_lanes);
  EXPECT_EQ(nc(states, cache), 0);
}

TEST(NoAtFaultCollisions, MovingStaticClassIsStillAStoppedTrack) {
  // A "moving" barrier (static classes are always STOPPED_TRACK) alongside in the ego's lane:
  // a lateral contact that would be ignored for a car counts 0.5 for a barrier.
  WorldObject barrier = alongside(-2, +1);
  barrier.cls = AgentClass::barrier;
  EXPECT_EQ(nc(drive({0, -2}, {5, 0}), road_cache({barrier})), 0.5);
}

TEST(NoAtFaultCollisions, RedLightsNeverCount) {
  OccupancyMap::RedLight light{77, pdm_test::rectangle(10, -4, 20, 0)};
  MetricCache cache = road_cache({}, {light});
  std::vector<EgoState> states = drive({0, -2}, {5, 0});
  EXPECT_EQ(nc(states, cache), 1);
  EXPECT_EQ(ttc(states, cache), 1);
}

TEST(NoAtFaultCollisions, RejectsMismatchedGeometry) {
  MetricCache cache = road_cache({});
  std::vector<EgoState> states = drive({0, -2}, {5, 0});
  PdmGeometry geometry = pdm_geometry(states, cache);
  geometry.steps.pop_back();
  EXPECT_THROW(no_at_fault_collisions(states, geometry, cache), Error);
}

// --- TTC -----------------------------------------------------------------------------------------

TEST(TimeToCollision, StoppedVehicleHalfASecondAheadFails) {
  // 10 m/s, the parked car's rear 5 m ahead of the ego front: the 0.6 s projection reaches it.
  MetricCache cache = road_cache({object("parked", AgentClass::vehicle, {4.049 + 5 + 2.3, -2})});
  EXPECT_EQ(ttc(drive({0, -2}, {10, 0}), cache), 0);
}

TEST(TimeToCollision, ProjectionReachesNinetenthsOfASecond) {
  // The pose stays put while the state says 10 m/s, so only the projections (≤ 0.9 s · 10 m/s =
  // 9 m) can reach the car: 8.5 m ahead of the front it is hit, 9.5 m ahead it is not.
  std::vector<EgoState> states = drive({0, -2}, {0, 0});
  for (EgoState& s : states) s.vx = 10;
  EXPECT_EQ(ttc(states, road_cache({object("car", AgentClass::vehicle, {4.049 + 8.5 + 2.3, -2})})), 0);
  EXPECT_EQ(ttc(states, road_cache({object("car", AgentClass::vehicle, {4.049 + 9.5 + 2.3, -2})})), 1);
}

TEST(TimeToCollision, VehicleBesideInTheOtherLanePasses) {
  // Same speed in lane 12 with 0.3 m of clearance: its right edge at y = −0.5515, the ego's left
  // side at −0.8515.
  MetricCache clear = road_cache({object("beside", AgentClass::vehicle, {1.461, -0.8515 + 0.3 + 1}, {10, 0})});
  EXPECT_EQ(ttc(drive({0, -2}, {10, 0}), clear), 1);
  // Overlapping the side while the ego keeps its lane: not ahead at t = 0 (53°), so it joins the
  // TTC ignore list before a projection could see it ahead.
  EXPECT_EQ(ttc(drive({0, -2}, {5, 0}), road_cache({alongside(-2, +1)})), 1);
}

TEST(TimeToCollision, SideContactOffASingleLaneFails) {
  // Straddling lanes 11 and 12: a contact that is not behind violates.
  EXPECT_EQ(ttc(drive({0, 0}, {5, 0}), road_cache({alongside(0, -1)})), 0);
  // Rear axle inside the intersection (no lanes there): the same.
  WorldObject in_junction = alongside(-2, +1);
  in_junction.box.center = SE2(210 + 1.461, in_junction.box.center.y, 0);
  EXPECT_EQ(ttc(drive({210, -2}, {5, 0}), road_cache({in_junction})), 0);
}

TEST(TimeToCollision, TrackBehindNeverViolates) {
  // Straddling at 2 m/s, a car at 10 m/s closing from behind: first contact at t = 2 in the 0.9 s
  // projection, with the car's centroid at t + 9 (−1, 0) straight behind the rear axle (0.4, 0).
  MetricCache cache = road_cache({object("car", AgentClass::vehicle, {-12, 0}, {10, 0})});
  EXPECT_EQ(ttc(drive({0, 0}, {2, 0}), cache), 1);
}

TEST(TimeToCollision, ProjectionCanSeeACarFromBehindAhead) {
  // NAVSIM's quirk (§5 TTC): the track is placed at t + f but the angle is taken from the rear
  // axle at t. At 5 m/s the same car first meets the 0.9 s projection at t = 9 with its centroid
  // at (6, 0), ahead of the rear axle (4.5, 0): a violation although it comes from behind.
  MetricCache cache = road_cache({object("car", AgentClass::vehicle, {-12, 0}, {10, 0})});
  EXPECT_EQ(ttc(drive({0, 0}, {5, 0}), cache), 0);
}

TEST(TimeToCollision, EgoAtRestNeverViolates) {
  // A car overlapping the ego's front from t = 0: ignored below 0.005 m/s, a violation above.
  MetricCache cache = road_cache({object("car", AgentClass::vehicle, {4.049 + 2.3 - 0.5, -2})});
  EXPECT_EQ(ttc(drive({0, -2}, {0, 0}), cache), 1);
  std::vector<EgoState> creeping = drive({0, -2}, {0, 0});
  for (EgoState& s : creeping) s.vx = 0.004;
  EXPECT_EQ(ttc(creeping, cache), 1);
  for (EgoState& s : creeping) s.vx = 0.006;
  EXPECT_EQ(ttc(creeping, cache), 0);
}

}  // namespace
}  // namespace sgdrive
