#include "scene/route.h"

#include <gtest/gtest.h>

#include <cmath>

namespace sgdrive {
namespace {

// --- driving command (navsim.md §1) on hand-built centerlines --------------------------------

Polyline arc_after_straight(double radius, int side /* +1 left, -1 right */) {
  std::vector<Vec2> p;
  for (double x = -30; x < 0; x += 1) p.push_back({x, 0});
  for (int i = 0; i <= 200; ++i) {
    double angle = M_PI * i / 200;  // a half circle
    p.push_back({radius * std::sin(angle), side * radius * (1 - std::cos(angle))});
  }
  return Polyline(p);
}

// Straight, then a short diagonal that reaches lateral offset `shift`, then straight again:
// 20 m beyond the ego (at x = -1, arc length 9) the centerline is at y = shift exactly.
Polyline shifted(double shift) {
  double dx = std::sqrt(25 - shift * shift);  // the diagonal is 5 m long
  return Polyline({{-10, 0}, {0, 0}, {dx, shift}, {100, shift}});
}

TEST(DrivingCommand, StraightIsForward) {
  Polyline line({{-50, 0}, {100, 0}});
  EXPECT_EQ(driving_command(line, SE2(0, 0.5, 0.1)), DrivingCommand::forward);
}

TEST(DrivingCommand, ArcsTurn) {
  // 20 m along a radius-10 arc is 2 rad: the point sits 10 (1 - cos 2) = 14.2 m to the side.
  EXPECT_EQ(driving_command(arc_after_straight(10, +1), SE2(0, 0, 0)), DrivingCommand::left);
  EXPECT_EQ(driving_command(arc_after_straight(10, -1), SE2(0, 0, 0)), DrivingCommand::right);
}

TEST(DrivingCommand, TwoMetreThreshold) {
  EXPECT_EQ(driving_command(shifted(1.9), SE2(-1, 0, 0)), DrivingCommand::forward);
  EXPECT_EQ(driving_command(shifted(2.1), SE2(-1, 0, 0)), DrivingCommand::left);
  EXPECT_EQ(driving_command(shifted(-1.9), SE2(-1, 0, 0)), DrivingCommand::forward);
  EXPECT_EQ(driving_command(shifted(-2.1), SE2(-1, 0, 0)), DrivingCommand::right);
}

TEST(DrivingCommand, EmptyIsUnknown) { EXPECT_EQ(driving_command(Polyline(), SE2()), DrivingCommand::unknown); }

// --- route centerline (navsim.md §9) on a hand-built map --------------------------------------
//
//   roadblock 1 (lanes 11 at y=+1.75, 12 at y=-1.75, x 0..50, heading +x)
//     -> roadblock connector 2 (connectors 21: 11->31, 22: 12->32, straight, x 50..60)
//     -> roadblock 3 (lanes 31, 32, x 60..110)
//   and a right turn: roadblock connector 4 (connector 41: 12 -> 51, radius 10)
//     -> roadblock 5 (lane 51 heading south at x = 60).

constexpr double kHalf = 1.75;

Ring band(const Polyline& line) {
  Polyline left = line.offset(kHalf), right = line.offset(-kHalf);
  Ring ring(left.points().begin(), left.points().end());
  ring.insert(ring.end(), right.points().rbegin(), right.points().rend());
  return ring;
}

Lane lane(MapId id, MapId roadblock, int index, Polyline baseline) {
  Lane l;
  l.id = id, l.roadblock_id = roadblock, l.lane_index = index, l.baseline = baseline, l.polygon = band(baseline);
  l.speed_limit_mps = 10;
  return l;
}

LaneConnector connector(MapId id, MapId rbc, MapId from, MapId to, Polyline baseline, TurnType turn) {
  LaneConnector c;
  c.id = id, c.roadblock_connector_id = rbc, c.exit_lane = from, c.entry_lane = to, c.baseline = baseline;
  c.polygon = band(baseline), c.turn = turn;
  return c;
}

Polyline straight(Vec2 a, Vec2 b) {
  std::vector<Vec2> p;
  for (int i = 0; i <= 10; ++i) p.push_back(a + (b - a) * (i / 10.0));
  return Polyline(p);
}

std::unique_ptr<Map> test_map() {
  auto map = std::make_unique<Map>();
  map->name = "route-test";
  map->lanes = {lane(11, 1, 0, straight({0, kHalf}, {50, kHalf})), lane(12, 1, 1, straight({0, -kHalf}, {50, -kHalf})),
                lane(31, 3, 0, straight({60, kHalf}, {110, kHalf})), lane(32, 3, 1, straight({60, -kHalf}, {110, -kHalf})),
                lane(51, 5, 0, straight({60, -11.75}, {60, -61.75}))};
  map->lanes[0].right_neighbor = 12, map->lanes[1].left_neighbor = 11;
  std::vector<Vec2> turn;
  for (int i = 0; i <= 20; ++i) {
    double a = M_PI / 2 * i / 20;
    turn.push_back({50 + 10 * std::sin(a), -11.75 + 10 * std::cos(a)});
  }
  map->lane_connectors = {connector(21, 2, 11, 31, straight({50, kHalf}, {60, kHalf}), TurnType::straight),
                          connector(22, 2, 12, 32, straight({50, -kHalf}, {60, -kHalf}), TurnType::straight),
                          connector(41, 4, 12, 51, Polyline(turn), TurnType::right)};
  map->roadblocks.resize(3);
  map->roadblocks[0].id = 1, map->roadblocks[1].id = 3, map->roadblocks[2].id = 5;
  map->roadblocks[0].polygon = {{0, -3.5}, {50, -3.5}, {50, 3.5}, {0, 3.5}};
  map->roadblocks[1].polygon = {{60, -3.5}, {110, -3.5}, {110, 3.5}, {60, 3.5}};
  map->roadblocks[2].polygon = map->lanes[4].polygon;
  map->roadblock_connectors.resize(2);
  map->roadblock_connectors[0].id = 2, map->roadblock_connectors[0].from_roadblock = 1, map->roadblock_connectors[0].to_roadblock = 3;
  map->roadblock_connectors[1].id = 4, map->roadblock_connectors[1].from_roadblock = 1, map->roadblock_connectors[1].to_roadblock = 5;
  map->finalize();
  return map;
}

void expect_on_line_y(const Polyline& line, double y) {
  ASSERT_GE(line.size(), 2u);
  for (Vec2 p : line.points()) EXPECT_NEAR(p.y, y, 1e-9);
}

TEST(RouteCenterline, FollowsTheLaneHoldingTheEgo) {
  auto map = test_map();
  Polyline right = route_centerline(*map, {1, 2, 3}, SE2(10, -kHalf, 0));
  expect_on_line_y(right, -kHalf);
  EXPECT_NEAR(right.front().x, 0, 1e-9);
  EXPECT_NEAR(right.back().x, 110, 1e-9);
  // Lane baselines are concatenated with their shared joint vertices kept (11 + 11 + 11).
  EXPECT_EQ(right.size(), 33u);
  Polyline left = route_centerline(*map, {1, 2, 3}, SE2(10, kHalf, 0));
  expect_on_line_y(left, kHalf);
  EXPECT_NEAR(left.back().x, 110, 1e-9);
}

TEST(RouteCenterline, TurnsWithTheRoute) {
  auto map = test_map();
  Polyline line = route_centerline(*map, {1, 4, 5}, SE2(10, -kHalf, 0));
  EXPECT_NEAR(line.back().x, 60, 1e-9);
  EXPECT_NEAR(line.back().y, -61.75, 1e-9);
  // 20 m ahead of x = 40: 10 m of lane, then 10 m (1 rad) into the radius-10 turn.
  Vec2 ahead(50 + 10 * std::sin(1.0), -11.75 + 10 * std::cos(1.0));
  ASSERT_LT(ahead.y - -kHalf, -2.0);
  EXPECT_EQ(driving_command(line, SE2(40, -kHalf, 0)), DrivingCommand::right);
}

TEST(RouteCenterline, WithoutAPathStopsAtTheDeepestLane) {
  // From the left lane the route's turn is unreachable: PDM's Dijkstra ends on the start lane.
  auto map = test_map();
  Polyline line = route_centerline(*map, {1, 4, 5}, SE2(10, kHalf, 0));
  expect_on_line_y(line, kHalf);
  EXPECT_NEAR(line.back().x, 50, 1e-9);
}

TEST(RouteCenterline, DuplicatesAndUnknownIdsAreDropped) {
  auto map = test_map();
  Polyline line = route_centerline(*map, {1, 1, 999, 2, 3, 2}, SE2(10, -kHalf, 0));
  expect_on_line_y(line, -kHalf);
  EXPECT_NEAR(line.back().x, 110, 1e-9);
  EXPECT_TRUE(route_centerline(*map, {998, 999}, SE2(10, -kHalf, 0)).empty());
  EXPECT_TRUE(route_centerline(*map, {}, SE2(10, -kHalf, 0)).empty());
}

TEST(RouteCenterline, OffTheLanesStartsFromTheClosestLane) {
  auto map = test_map();
  // Beside the road, 2 m right of lane 12's edge: no lane contains the rear axle or the centre.
  Polyline line = route_centerline(*map, {1, 2, 3}, SE2(20, -7.5, 0));
  expect_on_line_y(line, -kHalf);
}

}  // namespace
}  // namespace sgdrive
