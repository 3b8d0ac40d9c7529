// The ego expert (docs/reference/simworld.md §3) over many towns and logs, checked with geometry directly at every
// 10 Hz step: its footprint never touches another actor's, all four corners stay in the drivable
// area of docs/reference/navsim.md §4 (roadblocks, intersections, car parks), it makes progress, its recorded
// dynamics stay within NAVSIM's comfort bounds, and its route runs ahead without closing a loop.
#include "simworld/expert.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <optional>
#include <set>

#include "geometry/geos.h"
#include "scene/ego_vehicle.h"
#include "simworld/simulation.h"
#include "simworld/town.h"

namespace sgdrive {
namespace {

constexpr int kTowns = 10, kLogsPerTown = 2;
constexpr double kLogSeconds = 60;  // 10 x 2 x 60 s = 20 min of driving

bool drivable(const Map& map, Vec2 p) {
  return !map.containing(p, MapLayer::roadblock).empty() || !map.containing(p, MapLayer::intersection).empty() ||
         !map.containing(p, MapLayer::carpark_area).empty();
}

bool in_route_block(const Map& map, MapId block, Vec2 p) {
  if (const Roadblock* rb = map.roadblock(block))
    for (MapId l : rb->lane_ids)
      if (point_in_ring(map.lane(l)->polygon, p)) return true;
  if (const RoadblockConnector* rbc = map.roadblock_connector(block))
    for (MapId c : rbc->lane_connector_ids)
      if (point_in_ring(map.lane_connector(c)->polygon, p)) return true;
  return false;
}

// Roadblock-connector pairs whose polygons overlap by more than NAVSIM's 1 m² loop criterion
// (docs/reference/navsim.md §9), by brute force over every pair with touching bounds.
std::set<std::pair<MapId, MapId>> overlapping_connectors(const Map& map) {
  std::set<std::pair<MapId, MapId>> pairs;
  const auto& g = map.roadblock_connectors;
  for (size_t i = 0; i < g.size(); ++i)
    for (size_t j = 0; j < g.size(); ++j)
      if (i != j && bounds_of(g[i].polygon).intersects(bounds_of(g[j].polygon)) &&
          Geometry::polygon(g[i].polygon).intersection(Geometry::polygon(g[j].polygon)).area() > 1.0)
        pairs.insert({g[i].id, g[j].id});
  return pairs;
}

bool closes_loop(const std::vector<MapId>& route, const std::set<std::pair<MapId, MapId>>& overlapping) {
  for (size_t i = 0; i < route.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (route[i] == route[j] || overlapping.count({route[j], route[i]})) return true;
  return false;
}

struct DrivingRecord {
  int64_t steps = 0, collisions = 0, off_road = 0, short_routes = 0, looping_routes = 0, off_route = 0;
  size_t shortest_route = 1000;
  double distance = 0;
  double max_abs_ax = 0, max_abs_ay = 0, max_jerk = 0, max_yaw_rate = 0;
  std::vector<double> log_speeds;
};

const DrivingRecord& record() {
  static const DrivingRecord r = [] {
    DrivingRecord r;
    SimulationConfig config;
    config.duration_s = kLogSeconds;
    for (int t = 0; t < kTowns; ++t) {
      auto map = generate_town(TownConfig{}, 500 + t, "expert-town");
      const auto overlapping = overlapping_connectors(*map);
      for (int l = 0; l < kLogsPerTown; ++l) {
        double travelled = 0;
        std::optional<WorldSnapshot> previous;
        auto check = [&](const WorldSnapshot& s) {
          ++r.steps;
          OrientedBox ego = ego_vehicle::footprint(s.ego.pose);
          for (const Actor& a : s.actors) r.collisions += ego.overlaps(a.footprint);
          for (Vec2 c : ego.corners())
            if (!drivable(*map, c)) {
              ++r.off_road;
              break;
            }
          const auto& route = s.route_roadblock_ids;
          // Coming back to a place takes at least a block's four roads and four junctions.
          r.short_routes += route.size() < 8;
          r.shortest_route = std::min(r.shortest_route, route.size());
          r.looping_routes += closes_loop(route, overlapping);
          bool on_route = false;
          for (size_t i = 0; i < std::min<size_t>(2, route.size()); ++i)
            on_route = on_route || in_route_block(*map, route[i], s.ego.pose.position());
          r.off_route += !on_route;
          if (previous) {
            travelled += distance(previous->ego.pose.position(), s.ego.pose.position());
            double yaw_rate = std::abs(wrap_angle(s.ego.pose.heading - previous->ego.pose.heading)) / 0.1;
            r.max_yaw_rate = std::max(r.max_yaw_rate, yaw_rate);
          }
          previous = s;
        };
        SimulatedLog log = simulate_log(*map, config, Rng(derive_seed(t, l)), check);
        r.distance += travelled;
        r.log_speeds.push_back(travelled / kLogSeconds);
        for (size_t i = 0; i < log.frames.size(); ++i) {
          const EgoStatus& e = log.frames[i].ego;
          r.max_abs_ax = std::max(r.max_abs_ax, std::abs(e.acceleration.x));
          r.max_abs_ay = std::max(r.max_abs_ay, std::abs(e.acceleration.y));
          if (i > 0) {
            double jerk = (e.acceleration.x - log.frames[i - 1].ego.acceleration.x) / 0.5;
            r.max_jerk = std::max(r.max_jerk, std::abs(jerk));
          }
        }
      }
    }
    return r;
  }();
  return r;
}

TEST(Expert, DrivesLongEnoughForTheChecksToMean) {
  const auto& r = record();
  EXPECT_GE(r.steps * 0.1, 10 * 60.0);  // at least 10 minutes of 10 Hz steps
  std::printf("expert: %ld steps, %.0f m, max |ax| %.2f, |ay| %.2f, jerk %.2f, yaw rate %.2f\n", long(r.steps), r.distance,
              r.max_abs_ax, r.max_abs_ay, r.max_jerk, r.max_yaw_rate);
}

TEST(Expert, NeverTouchesAnotherActor) { EXPECT_EQ(record().collisions, 0) << "over " << record().steps << " steps"; }

TEST(Expert, StaysInTheDrivableArea) { EXPECT_EQ(record().off_road, 0) << "over " << record().steps << " steps"; }

TEST(Expert, MakesProgress) {
  const auto& r = record();
  double mean = r.distance / (kLogSeconds * double(r.log_speeds.size()));
  EXPECT_GT(mean, 3.0);
  // No log stands still throughout (a long red light or a left turn against busy oncoming
  // traffic may hold it for most of one).
  for (double v : r.log_speeds) EXPECT_GT(v * kLogSeconds, 5.0);
}

TEST(Expert, RecordedDynamicsAreComfortable) {
  const auto& r = record();
  // NAVSIM's bounds (docs/reference/navsim.md §5 C): lon. accel. (-4.05, 2.40), lat. 4.89, yaw rate 0.95.
  EXPECT_LT(r.max_abs_ax, 4.05);
  EXPECT_LT(r.max_abs_ay, 4.89);
  EXPECT_LT(r.max_yaw_rate, 0.95);
  // Raw 2 Hz differences of the longitudinal acceleration (NAVSIM smooths over 4 s first): at
  // most the expert's brake-release rate of 8 m/s^3 held for a whole frame.
  EXPECT_LE(r.max_jerk, 8.0 + 1e-9);
}

TEST(Expert, RouteStartsAtTheEgoAndNeverLoops) {
  // No block twice and no junction movement crossing an earlier one (NAVSIM cuts routes there,
  // and EP's projection onto a centerline that passes a place twice jumps to the later pass).
  EXPECT_EQ(record().looping_routes, 0);
  EXPECT_EQ(record().short_routes, 0) << "shortest route " << record().shortest_route << " blocks";
  // The rear axle lies in a lane of the block behind or of the current one.
  EXPECT_EQ(record().off_route, 0);
}

TEST(ExpertConfig, RejectsBadFieldsByName) {
  auto read = [](nlohmann::json j) {
    ConfigReader r(j, "expert.json");
    ExpertConfig c;
    read_config(r, c);
    return c;
  };
  EXPECT_DOUBLE_EQ(read({{"speed_factor_max", 0.95}}).speed_factor_max, 0.95);
  try {
    read({{"comfort_decel_min", 9.0}});
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("comfort_decel_min"), std::string::npos);
  }
  // A maximum below its minimum is out of range.
  EXPECT_THROW(read({{"time_headway_min", 2.0}, {"time_headway_max", 1.5}}), Error);
  EXPECT_THROW(read({{"speed_factor", 1.0}}), Error);  // unknown key
}

}  // namespace
}  // namespace sgdrive
