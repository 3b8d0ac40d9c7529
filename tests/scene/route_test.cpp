#include "scene/route.h"

#include <gtest/gtest.h>

#include <cmath>

namespace sgdrive {
namespace {

// --- driving command (docs/reference/navsim.md §1) on hand-built centerlines --------------------------------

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

// --- route centerline (docs/reference/navsim.md §9) on a hand-built map --------------------------------------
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

Polyline centerline(const Map& map, const std::vector<MapId>& route, const SE2& rear_axle) {
  return pdm_route(map, route, rear_axle).centerline.line();
}

void expect_on_line_y(const Polyline& line, double y) {
  ASSERT_GE(line.size(), 2u);
  for (Vec2 p : line.points()) EXPECT_NEAR(p.y, y, 1e-9);
}

TEST(RouteCenterline, FollowsTheLaneHoldingTheEgo) {
  auto map = test_map();
  Polyline right = centerline(*map, {1, 2, 3}, SE2(10, -kHalf, 0));
  expect_on_line_y(right, -kHalf);
  EXPECT_NEAR(right.front().x, 0, 1e-9);
  EXPECT_NEAR(right.back().x, 110, 1e-9);
  // Lane baselines are concatenated with their shared joint vertices kept (11 + 11 + 11).
  EXPECT_EQ(right.size(), 33u);
  Polyline left = centerline(*map, {1, 2, 3}, SE2(10, kHalf, 0));
  expect_on_line_y(left, kHalf);
  EXPECT_NEAR(left.back().x, 110, 1e-9);
}

TEST(RouteCenterline, TurnsWithTheRoute) {
  auto map = test_map();
  Polyline line = centerline(*map, {1, 4, 5}, SE2(10, -kHalf, 0));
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
  Polyline line = centerline(*map, {1, 4, 5}, SE2(10, kHalf, 0));
  expect_on_line_y(line, kHalf);
  EXPECT_NEAR(line.back().x, 50, 1e-9);
}

TEST(RouteCenterline, DuplicatesAndUnknownIdsAreDropped) {
  auto map = test_map();
  Polyline line = centerline(*map, {1, 1, 999, 2, 3, 2}, SE2(10, -kHalf, 0));
  expect_on_line_y(line, -kHalf);
  EXPECT_NEAR(line.back().x, 110, 1e-9);
  EXPECT_TRUE(centerline(*map, {998, 999}, SE2(10, -kHalf, 0)).empty());
  EXPECT_TRUE(centerline(*map, {}, SE2(10, -kHalf, 0)).empty());
}

TEST(RouteCenterline, OffTheLanesStartsFromTheClosestLane) {
  auto map = test_map();
  // Beside the road, 2 m right of lane 12's edge: no lane contains the rear axle or the centre.
  Polyline line = centerline(*map, {1, 2, 3}, SE2(20, -7.5, 0));
  expect_on_line_y(line, -kHalf);
}

// --- NAVSIM's Dijkstra: a lane reached twice keeps the parent that queued it first -------------
//
//   lane 1 (block 10, x 0..50) -> connector 2 (block 20, 5 m straight) -> lane 4 (block 30, 50 m)
//                              -> connector 3 (block 20, a 20.6 m detour) -> lane 4
// Both connectors are expanded before lane 4 (dist 1 + 5 = 6, 1 + 20.6), and the detour's alt
// (21.6 + 50) is costlier than the straight one's (6 + 50), so lane 4 keeps connector 2 as its
// parent although connector 3 reached it last: the path is 50 + 5 + 50 = 105 m.
std::unique_ptr<Map> two_connector_map() {
  auto map = std::make_unique<Map>();
  map->name = "dijkstra-test";
  map->lanes = {lane(1, 10, 0, straight({0, 0}, {50, 0})), lane(4, 30, 0, straight({55, 0}, {105, 0}))};
  map->lane_connectors = {connector(2, 20, 1, 4, straight({50, 0}, {55, 0}), TurnType::straight),
                          connector(3, 20, 1, 4, Polyline({{50, 0}, {52.5, 10}, {55, 0}}), TurnType::straight)};
  map->roadblocks.resize(2);
  map->roadblocks[0].id = 10, map->roadblocks[0].polygon = map->lanes[0].polygon;
  map->roadblocks[1].id = 30, map->roadblocks[1].polygon = map->lanes[1].polygon;
  map->roadblock_connectors.resize(1);
  map->roadblock_connectors[0].id = 20, map->roadblock_connectors[0].from_roadblock = 10;
  map->roadblock_connectors[0].to_roadblock = 30;
  map->finalize();
  return map;
}

TEST(ShortestLanePath, AQueuedLaneIsReparentedOnlyByACheaperPath) {
  auto map = two_connector_map();
  const std::vector<LaneGraphNode> lanes = {{1, false}, {2, true}, {3, true}, {4, false}};
  const std::vector<LaneGraphNode> path = shortest_lane_path(*map, lanes, {1, false}, {30, false});
  const std::vector<LaneGraphNode> expected = {{1, false}, {2, true}, {4, false}};
  EXPECT_EQ(path, expected);
  const PdmRoute route = pdm_route(*map, {10, 20, 30}, SE2(10, 0, 0));
  // 11 + 11 + 11 vertices; the straight connector's 5 m between the lanes.
  EXPECT_NEAR(route.centerline.length(), 105, 1e-9);
  EXPECT_EQ(route.centerline.size(), 33u);
}

TEST(ShortestLanePath, WithoutTheGoalTheCheapestDeepestLaneEndsThePath) {
  auto map = two_connector_map();
  // Lane 4 is not a candidate: the deepest expanded lanes are the two connectors (depth 2); the
  // cheaper one ends the path.
  const std::vector<LaneGraphNode> lanes = {{1, false}, {3, true}, {2, true}};
  const std::vector<LaneGraphNode> path = shortest_lane_path(*map, lanes, {1, false}, {30, false});
  const std::vector<LaneGraphNode> expected = {{1, false}, {2, true}};
  EXPECT_EQ(path, expected);
}

// --- the centerline's discrete path (docs/reference/navsim.md §9) ------------------------------------------

TEST(PdmRoute, CenterlineVerticesKeepTheirLanesHeadings) {
  auto map = test_map();
  const PdmRoute route = pdm_route(*map, {1, 4, 5}, SE2(10, -kHalf, 0));
  const std::vector<SE2>& states = route.centerline.states();
  // Lane 12 (11 vertices, heading 0), then connector 41's 21 vertices, whose first heads along
  // its first chord, then lane 51 heading south; each lane's last vertex repeats its last chord.
  ASSERT_EQ(states.size(), 11u + 21u + 11u);
  EXPECT_DOUBLE_EQ(states[10].heading, 0);
  const Polyline& turn = map->lane_connector(41)->baseline;
  const Vec2 chord = turn.points()[1] - turn.points()[0];
  EXPECT_DOUBLE_EQ(states[11].heading, std::atan2(chord.y, chord.x));
  EXPECT_NEAR(states.back().heading, -M_PI / 2, 1e-12);
  EXPECT_EQ(route.start, (LaneGraphNode{12, false}));
}

// --- route correction (docs/reference/navsim.md §9) --------------------------------------------------------

std::vector<MapId> ids(const std::vector<RouteBlock>& blocks) {
  std::vector<MapId> out;
  for (const RouteBlock& b : blocks) out.push_back(b.id);
  return out;
}

TEST(RouteCorrection, AnOffRouteStartIsJoinedByTheBackwardSearch) {
  auto map = test_map();
  // The route starts at roadblock 3; the ego is in lane 12 of roadblock 1, two blocks before it.
  const PdmRoute route = pdm_route(*map, {3}, SE2(10, -kHalf, 0));
  EXPECT_EQ(ids(route.blocks), (std::vector<MapId>{1, 2, 3}));
  EXPECT_EQ(route.start, (LaneGraphNode{12, false}));
  EXPECT_NEAR(route.centerline.states().front().x, 0, 1e-9);
  EXPECT_NEAR(route.centerline.states().back().x, 110, 1e-9);
  // Uncorrected, the centerline would have begun on roadblock 3 (x ≥ 60).
}

TEST(RouteCorrection, AMissingLinkIsFilledIn) {
  auto map = test_map();
  EXPECT_EQ(ids(corrected_route(*map, {{1, false}, {3, false}}, SE2(10, -kHalf, 0))), (std::vector<MapId>{1, 2, 3}));
  // A linked route is left alone.
  EXPECT_EQ(ids(corrected_route(*map, {{1, false}, {2, true}, {3, false}}, SE2(10, -kHalf, 0))),
            (std::vector<MapId>{1, 2, 3}));
}

// The test map with polygons on its two roadblock connectors: block 2 covers x 50..60, |y| ≤ 3.5;
// block 4 spans x 50..60 from y = −12 to `top`.
std::unique_ptr<Map> overlapping_connectors_map(double top) {
  auto base = test_map();
  auto map = std::make_unique<Map>();
  map->name = base->name;
  map->lanes = base->lanes, map->lane_connectors = base->lane_connectors;
  map->roadblocks = base->roadblocks, map->roadblock_connectors = base->roadblock_connectors;
  map->roadblock_connectors[0].polygon = {{50, -3.5}, {60, -3.5}, {60, 3.5}, {50, 3.5}};
  map->roadblock_connectors[1].polygon = {{50, -12}, {60, -12}, {60, top}, {50, top}};
  map->finalize();
  return map;
}

TEST(RouteCorrection, ALoopIsCutAtTheOverlappingConnector) {
  // Route 1 -> 2 -> 4 (not linked: no path leads from 2 to 4, so nothing is inserted); 4 overlaps
  // 2 by 10 × 3.5 = 35 m²: the route ends before 4.
  const std::vector<RouteBlock> route = {{1, false}, {2, true}, {4, true}};
  EXPECT_EQ(ids(corrected_route(*overlapping_connectors_map(0), route, SE2(10, -kHalf, 0))),
            (std::vector<MapId>{1, 2}));
  // An overlap of 10 × 0.05 = 0.5 m² is not a loop.
  EXPECT_EQ(ids(corrected_route(*overlapping_connectors_map(-3.45), route, SE2(10, -kHalf, 0))),
            (std::vector<MapId>{1, 2, 4}));
}

}  // namespace
}  // namespace sgdrive
