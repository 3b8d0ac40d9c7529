// The traffic simulation (docs/reference/simworld.md §2, §4): deterministic per seed, 2 Hz frames from a 10 Hz
// world, lights cycling green -> yellow -> red, NPC vehicles that stop for red, pedestrians and
// cyclists of the right classes and sizes, persistent track tokens, and a strict config reader.
#include "simworld/simulation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <set>

#include "simworld/town.h"

namespace sgdrive {
namespace {

SimulationConfig short_config(double seconds) {
  SimulationConfig c;
  c.duration_s = seconds;
  c.warmup_s = 2;
  return c;
}

const Map& town(int index) {
  static std::map<int, std::shared_ptr<Map>> towns;
  auto& map = towns[index];
  if (!map) map = generate_town(TownConfig{}, 900 + index, "sim-town");
  return *map;
}

bool same_box(const OrientedBox& a, const OrientedBox& b) {
  return a.center.x == b.center.x && a.center.y == b.center.y && a.center.heading == b.center.heading &&
         a.length == b.length && a.width == b.width;
}

bool same_frame(const WorldSnapshot& a, const WorldSnapshot& b) {
  if (a.timestamp_us != b.timestamp_us || a.actors.size() != b.actors.size() || a.command != b.command ||
      a.route_roadblock_ids != b.route_roadblock_ids || a.traffic_lights.size() != b.traffic_lights.size())
    return false;
  if (a.ego.pose.x != b.ego.pose.x || a.ego.pose.y != b.ego.pose.y || a.ego.pose.heading != b.ego.pose.heading ||
      !(a.ego.velocity == b.ego.velocity) || !(a.ego.acceleration == b.ego.acceleration))
    return false;
  for (size_t i = 0; i < a.actors.size(); ++i) {
    const Actor &x = a.actors[i], &y = b.actors[i];
    if (x.track_token != y.track_token || x.cls != y.cls || !same_box(x.footprint, y.footprint) ||
        !(x.velocity == y.velocity) || x.height != y.height)
      return false;
  }
  for (size_t i = 0; i < a.traffic_lights.size(); ++i)
    if (a.traffic_lights[i].lane_connector_id != b.traffic_lights[i].lane_connector_id ||
        a.traffic_lights[i].state != b.traffic_lights[i].state)
      return false;
  return true;
}

TEST(Simulation, SameSeedSameLogOtherSeedOtherLog) {
  SimulationConfig c = short_config(8);
  SimulatedLog a = simulate_log(town(0), c, Rng(7)), b = simulate_log(town(0), c, Rng(7)), other = simulate_log(town(0), c, Rng(8));
  ASSERT_EQ(a.frames.size(), b.frames.size());
  for (size_t i = 0; i < a.frames.size(); ++i) EXPECT_TRUE(same_frame(a.frames[i], b.frames[i])) << "frame " << i;
  ASSERT_EQ(other.frames.size(), a.frames.size());
  EXPECT_FALSE(same_frame(a.frames.back(), other.frames.back()));
}

TEST(Simulation, RecordsTwoHertzFramesFromZero) {
  SimulatedLog log = simulate_log(town(0), short_config(10), Rng(3));
  ASSERT_EQ(log.frames.size(), 20u);
  for (size_t i = 0; i < log.frames.size(); ++i) {
    const WorldSnapshot& f = log.frames[i];
    EXPECT_EQ(f.timestamp_us, int64_t(i) * 500000);
    EXPECT_GE(f.route_roadblock_ids.size(), 8u);  // it stops before closing a loop (expert_test)
    EXPECT_NE(f.command, DrivingCommand::unknown);
  }
}

// A 60 s log of one town watched at every 10 Hz step.
struct Watch {
  std::vector<WorldSnapshot> steps;
};

const Watch& watched(int town_index, uint64_t seed) {
  static std::map<std::pair<int, uint64_t>, Watch> cache;
  Watch& w = cache[{town_index, seed}];
  if (w.steps.empty()) simulate_log(town(town_index), short_config(60), Rng(seed), [&](const WorldSnapshot& s) { w.steps.push_back(s); });
  return w;
}

TEST(Simulation, LightsCycleGreenYellowRed) {
  const Map& map = town(0);
  size_t signalised = 0;
  for (const auto& c : map.lane_connectors) signalised += c.has_traffic_light;
  ASSERT_GT(signalised, 0u);
  const Watch& w = watched(0, 11);
  std::map<MapId, std::set<TrafficLightState>> seen;
  std::map<MapId, int> yellow_run;
  std::vector<int> yellow_lengths;
  for (const auto& s : w.steps) {
    ASSERT_EQ(s.traffic_lights.size(), signalised);  // every signalised connector, every step
    for (const auto& l : s.traffic_lights) {
      seen[l.lane_connector_id].insert(l.state);
      bool first_step = &s == &w.steps.front();
      int& run = yellow_run[l.lane_connector_id];
      if (l.state == TrafficLightState::yellow) {
        run = first_step ? -1000000 : run + 1;  // a yellow already on at the start is not timed
      } else {
        if (run > 0) yellow_lengths.push_back(run);
        run = 0;
      }
    }
  }
  // 60 s spans more than one cycle of every intersection (at most 4 phases of 16 + 3 + 2 s).
  int full_cycles = 0;
  for (const auto& [id, states] : seen) full_cycles += states.size() == 3;
  EXPECT_GT(full_cycles, int(signalised) / 2);
  ASSERT_FALSE(yellow_lengths.empty());
  for (int n : yellow_lengths)
    if (n < 29 || n > 31) ADD_FAILURE() << "a yellow lasted " << n << " steps (3 s = 30 expected)";
}

// Where drivers stop for a connector: the near edge of its exit lane's stop line, measured along
// the lane's direction at its end.
struct StopLineCheck {
  Vec2 lane_end, direction;
  double near_edge = 0, half_width = 1.9;
  std::vector<MapId> connectors;
};

std::vector<StopLineCheck> signalised_stop_lines(const Map& map) {
  std::map<MapId, StopLineCheck> by_lane;
  for (const auto& c : map.lane_connectors) {
    if (!c.has_traffic_light || c.stop_line_ids.empty()) continue;
    const Lane* lane = map.lane(c.exit_lane);
    StopLineCheck& check = by_lane[c.exit_lane];
    const auto& p = lane->baseline.points();
    check.lane_end = p.back();
    check.direction = (p.back() - p[p.size() - 2]).normalized();
    check.near_edge = 1e9;
    for (MapId id : c.stop_line_ids)
      for (const auto& line : map.stop_lines)
        if (line.id == id)
          for (Vec2 v : line.polygon) check.near_edge = std::min(check.near_edge, dot(v - check.lane_end, check.direction));
    check.connectors.push_back(c.id);
  }
  std::vector<StopLineCheck> out;
  for (auto& [lane, check] : by_lane) out.push_back(check);
  return out;
}

TEST(Simulation, NpcVehiclesStopAtRedLights) {
  int violations = 0, crossings = 0;
  for (int t = 0; t < 3; ++t) {
    const Map& map = town(t);
    auto lines = signalised_stop_lines(map);
    const Watch& w = watched(t, 11);
    std::map<MapId, double> red_since;  // connector -> time it turned red
    for (size_t k = 1; k < w.steps.size(); ++k) {
      const WorldSnapshot &before = w.steps[k - 1], &now = w.steps[k];
      double time = now.timestamp_us * 1e-6;
      for (const auto& l : now.traffic_lights) {
        if (l.state != TrafficLightState::red) red_since.erase(l.lane_connector_id);
        else red_since.emplace(l.lane_connector_id, time);
      }
      std::map<std::string, const Actor*> earlier;
      for (const Actor& a : before.actors) earlier[a.track_token] = &a;
      for (const Actor& a : now.actors) {
        if (a.cls != AgentClass::vehicle || !earlier.count(a.track_token)) continue;
        auto front = [](const Actor& x) { return x.footprint.center.apply({x.footprint.length / 2, 0}); };
        Vec2 f0 = front(*earlier[a.track_token]), f1 = front(a);
        for (const auto& line : lines) {
          double d0 = dot(f0 - line.lane_end, line.direction), d1 = dot(f1 - line.lane_end, line.direction);
          if (!(d0 < line.near_edge && d1 >= line.near_edge)) continue;
          if (std::abs(cross(line.direction, f1 - line.lane_end)) > line.half_width) continue;
          if (dot(a.footprint.center.forward(), line.direction) < 0.8) continue;
          ++crossings;
          // Red for a second already: not a driver that committed on yellow.
          bool red = std::all_of(line.connectors.begin(), line.connectors.end(),
                                 [&](MapId c) { return red_since.count(c) && time - red_since[c] >= 1.0; });
          violations += red;
        }
      }
    }
  }
  EXPECT_GT(crossings, 20);  // the check sees vehicles crossing stop lines at all
  EXPECT_EQ(violations, 0);
}

TEST(Simulation, PedestriansAndCyclistsHaveTheirClassesAndSizes) {
  std::map<AgentClass, int> counts;
  int pedestrians_on_roads = 0;
  for (int t = 0; t < 3; ++t) {
    const Map& map = town(t);
    const Watch& w = watched(t, 11);
    for (size_t k = 0; k < w.steps.size(); k += 10)
      for (const Actor& a : w.steps[k].actors) {
        ++counts[a.cls];
        double speed = a.velocity.norm();
        if (a.cls == AgentClass::pedestrian) {
          EXPECT_GE(a.footprint.length, 0.45);
          EXPECT_LE(a.footprint.length, 0.7);
          EXPECT_GE(a.footprint.width, 0.5);
          EXPECT_LE(a.footprint.width, 0.7);
          EXPECT_GE(a.height, 1.5);
          EXPECT_LE(a.height, 1.9);
          EXPECT_LE(speed, 1.5 + 1e-9);
          Vec2 p = a.footprint.center.position();
          pedestrians_on_roads += !map.containing(p, MapLayer::roadblock).empty();
        } else if (a.cls == AgentClass::bicycle) {
          EXPECT_GE(a.footprint.length, 1.5);
          EXPECT_LE(a.footprint.length, 2.0);
          EXPECT_LE(a.footprint.width, 0.8);
          EXPECT_LE(speed, 6.0 + 1e-6);
        } else if (!is_dynamic(a.cls)) {
          EXPECT_EQ(speed, 0.0);
        }
      }
  }
  EXPECT_GT(counts[AgentClass::vehicle], 0);
  EXPECT_GT(counts[AgentClass::pedestrian], 0);
  EXPECT_GT(counts[AgentClass::bicycle], 0);
  EXPECT_GT(counts[AgentClass::traffic_cone] + counts[AgentClass::barrier] + counts[AgentClass::generic_object], 0);
  EXPECT_GT(pedestrians_on_roads, 0);  // some cross
}

TEST(Simulation, TokensArePersistentHexAndVelocitiesMatchMotion) {
  const Watch& w = watched(1, 11);
  std::map<std::string, const Actor*> previous;
  int checked = 0;
  for (const auto& s : w.steps) {
    std::map<std::string, const Actor*> current;
    for (const Actor& a : s.actors) {
      ASSERT_EQ(a.track_token.size(), 16u);
      for (char ch : a.track_token) ASSERT_TRUE(std::isxdigit(static_cast<unsigned char>(ch)));
      ASSERT_TRUE(current.emplace(a.track_token, &a).second) << "duplicate token " << a.track_token;
      auto it = previous.find(a.track_token);
      if (it == previous.end() || a.cls != AgentClass::vehicle) continue;
      ++checked;
      // World-frame velocity: the displacement over 0.1 s lies between the two velocities'.
      Vec2 moved = a.footprint.center.position() - it->second->footprint.center.position();
      Vec2 expected = (a.velocity + it->second->velocity) * 0.05;
      EXPECT_LT(distance(moved, expected), 0.15) << a.track_token;
    }
    previous = current;
  }
  EXPECT_GT(checked, 1000);
}

TEST(Idm, StandsStillAtTheEquilibriumGap) {
  DriverStyle style;
  style.max_accel = 1.5, style.comfort_decel = 2.0, style.time_headway = 1.5;
  // Following at the leader's speed v, IDM is in equilibrium at s = (s0 + v T) / sqrt(1 - (v/v0)^4).
  double v = 10, v0 = 15, s0 = 2;
  double gap = (s0 + v * 1.5) / std::sqrt(1 - std::pow(v / v0, 4));
  EXPECT_NEAR(idm_acceleration(style, v, v0, gap, v, s0), 0.0, 1e-12);
  EXPECT_GT(idm_acceleration(style, v, v0, gap + 1, v, s0), 0.0);
  EXPECT_LT(idm_acceleration(style, v, v0, gap - 1, v, s0), 0.0);
  EXPECT_DOUBLE_EQ(idm_free(style, 0, v0), 1.5);
}

TEST(LateralProfile, SmoothRampBetweenKnots) {
  LateralProfile p;
  p.plan({{10, 0}, {30, 2}});
  EXPECT_EQ(p.offset_at(0), 0);
  EXPECT_EQ(p.offset_at(40), 2);
  EXPECT_NEAR(p.offset_at(20), 1.0, 1e-12);  // symmetric ramp: half way at the middle
  // Slope and curvature vanish at both knots; at the middle the quintic's slope is 30/16 per
  // unit length, times the 2 m shift over 20 m.
  for (double s : {10.0, 30.0}) {
    EXPECT_NEAR(p.slope_at(s), 0.0, 1e-12);
    EXPECT_NEAR(p.curvature_at(s), 0.0, 1e-12);
  }
  EXPECT_NEAR(p.slope_at(20), 2 * 30.0 / 16 / 20, 1e-12);
  // The slope is the derivative of the offset (central difference).
  for (double s = 11; s < 30; s += 2.5) EXPECT_NEAR(p.slope_at(s), (p.offset_at(s + 1e-5) - p.offset_at(s - 1e-5)) / 2e-5, 1e-7);
  EXPECT_TRUE(p.settled(30));
  EXPECT_FALSE(p.settled(29));
}

TEST(SimulationConfig, ReadsFieldsAndNamesBadOnes) {
  auto read = [](const std::string& text) {
    ConfigReader r(nlohmann::json::parse(text), "sim.json");
    SimulationConfig c;
    read_config(r, c);
    return c;
  };
  SimulationConfig c = read(R"({"duration_s": 20, "vehicles_per_km": 3, "npc": {"lane_change_rate_per_min": 1},
                                "lights": {"yellow_s": 4}, "expert": {"speed_factor_max": 0.95},
                                "pedestrians": {"jaywalk_rate_per_min": 0}, "static": {"carpark_fill": 0.2}})");
  EXPECT_EQ(c.duration_s, 20);
  EXPECT_EQ(c.vehicles_per_km, 3);
  EXPECT_EQ(c.npc.lane_change_rate_per_min, 1);
  EXPECT_EQ(c.lights.yellow_s, 4);
  EXPECT_EQ(c.expert.speed_factor_max, 0.95);
  EXPECT_EQ(c.pedestrians.jaywalk_rate_per_min, 0);
  EXPECT_EQ(c.statics.carpark_fill, 0.2);
  for (const auto& [text, key] : std::vector<std::pair<std::string, std::string>>{
           {R"({"vehicles_per_km": -1})", "vehicles_per_km"},
           {R"({"warmup": 3})", "warmup"},
           {R"({"lights": {"yellow_s": "long"}})", "yellow_s"},
           {R"({"npc": {"cyclist_speed_max": 1}})", "cyclist_speed_max"},
           {R"({"static": {"max_intrusion": 2}})", "max_intrusion"},
           {R"({"pedestrians": {"crossing": 0.5}})", "crossing"}}) {
    try {
      read(text);
      ADD_FAILURE() << text << " was accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace sgdrive
