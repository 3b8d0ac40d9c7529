// A hand-built metric cache for the NC / DAC / DDC / TTC tests: a straight road along +x with
// objects placed by hand, so every expected value can be worked out on paper.
//
//   y = 8  ┌──────────── lane 21 (roadblock 20, westbound: oncoming, not on the route) ──┐┌──────┐
//   y = 4  ├──────────── lane 12 (roadblock 10, eastbound, route) ───────────────────────┤│ int. │
//   y = 0  ├──────────── lane 11 (roadblock 10, eastbound, route) ───────────────────────┤│  30  │
//   y = -4 └──────────── x = -100 ... 200 ────────────────────────────────────────────────┘└──────┘
//                                                                                   x = 200 ... 230
#pragma once

#include <vector>

#include "metrics/metric_cache.h"

namespace sgdrive::pdm_test {

inline Ring rectangle(double x0, double y0, double x1, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

inline Lane lane(MapId id, MapId roadblock, int index, double y0, double y1, bool eastbound) {
  Lane l;
  l.id = id;
  l.roadblock_id = roadblock;
  l.lane_index = index;
  double y = (y0 + y1) / 2;
  l.baseline = eastbound ? Polyline({{-100, y}, {200, y}}) : Polyline({{200, y}, {-100, y}});
  l.polygon = rectangle(-100, y0, 200, y1);
  return l;
}

// An object of the observation; it moves by `velocity` every step (0.1 s) from step 0 on.
inline WorldObject object(const std::string& token, AgentClass cls, Vec2 center, Vec2 velocity = {},
                          double length = 4.6, double width = 2) {
  WorldObject o;
  o.token = token;
  o.cls = cls;
  o.box = {SE2(center, 0), length, width};
  o.velocity = velocity;
  return o;
}

// The road's metric cache with an observation of `objects` (51 steps for v1, 41 for v2) and, at
// every step, `red_lights`.
inline MetricCache road_cache(const std::vector<WorldObject>& objects,
                              const std::vector<OccupancyMap::RedLight>& red_lights = {},
                              NavsimVersion version = NavsimVersion::v1) {
  Map map;
  map.name = "pdm_test_road";
  map.lanes = {lane(11, 10, 1, -4, 0, true), lane(12, 10, 0, 0, 4, true), lane(21, 20, 0, 4, 8, false)};
  Roadblock eastbound, westbound;
  eastbound.id = 10;
  eastbound.polygon = rectangle(-100, -4, 200, 4);
  westbound.id = 20;
  westbound.polygon = rectangle(-100, 4, 200, 8);
  map.roadblocks = {eastbound, westbound};
  map.intersections = {MapArea{30, rectangle(200, -4, 230, 8)}};
  map.finalize();

  MetricCache cache;
  cache.token = "pdm_test_road";
  cache.version = version;
  cache.drivable_area = DrivableAreaMap(map, {50, 2}, 300);
  cache.route_lanes.lanes = {{11, false}, {12, false}};
  for (int step = 0; step < observation_steps(version); ++step) {
    std::vector<WorldObject> at_step = objects;
    for (WorldObject& o : at_step) {
      Vec2 moved = o.box.center.position() + o.velocity * (Observation::kStepS * step);
      o.box.center = SE2(moved, o.box.center.heading);
    }
    cache.observation.steps.emplace_back(std::move(at_step), red_lights);
  }
  return cache;
}

// The road with the ego on lane 11's centre line y = -2, heading +x at 10 m/s, and the route
// centerline along that lane up to x = `centerline_end`.
inline MetricCache cruising_cache(const std::string& token, const std::vector<WorldObject>& objects = {},
                                  const std::vector<OccupancyMap::RedLight>& red_lights = {},
                                  NavsimVersion version = NavsimVersion::v1, double centerline_end = 200) {
  MetricCache cache = road_cache(objects, red_lights, version);
  cache.token = token;
  cache.ego.pose = SE2(0, -2, 0);
  cache.ego.velocity = {10, 0};
  cache.timestamp_us = 1'000'000;
  cache.centerline = DiscretePath(discrete_states(Polyline({{-100, -2}, {centerline_end, -2}})));
  return cache;
}

// Straight ahead at `speed`: poses (speed·0.5·k, 0, 0), k = 1..8.
inline Trajectory straight(double speed) {
  Trajectory t;
  for (int k = 1; k <= 8; ++k) t.poses.emplace_back(speed * 0.5 * k, 0.0, 0.0);
  return t;
}

// 41 ego states (4 s at 0.1 s) heading +x from rear axle `start` at constant world `velocity`
// (with heading 0 the vehicle frame is the world frame).
inline std::vector<EgoState> drive(Vec2 start, Vec2 velocity) {
  std::vector<EgoState> states(41);
  for (int t = 0; t < 41; ++t) {
    Vec2 p = start + velocity * (0.1 * t);
    states[t].x = p.x;
    states[t].y = p.y;
    states[t].vx = velocity.x;
    states[t].vy = velocity.y;
    states[t].time_us = t * 100000;
  }
  return states;
}

}  // namespace sgdrive::pdm_test
