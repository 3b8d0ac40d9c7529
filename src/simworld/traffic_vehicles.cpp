#include "simworld/traffic_vehicles.h"

#include <algorithm>
#include <cmath>

namespace sgdrive {
namespace {

// Kerb clearance of a cyclist's outer edge, m.
constexpr double kCyclistKerbClearance = 0.35;
// Longest sideways detour an NPC takes around a static object, m.
constexpr double kNpcMaxNudge = 1.0;

void set_extents(Driver& d) { d.front = d.rear = d.length / 2; }

// Tries the neighbouring lanes of the current lane, in random order.
bool try_lane_change(Driver& d, const TrafficScene& scene, Rng& rng, std::set<MapId>& claimed) {
  const PathElement& e = d.path.element_at(d.s);
  if (e.node.is_connector || d.v < 2.0) return false;
  double length = std::clamp(d.v * 5, 25.0, 70.0);
  if (e.s1 - d.s < length + 15) return false;  // finish before the junction
  const Lane* lane = scene.map.lane(e.node.id);
  std::vector<MapId> sides;
  for (MapId n : {lane->left_neighbor, lane->right_neighbor})
    if (n != kNoId && scene.graph.live({n, false}) && !claimed.count(n)) sides.push_back(n);
  if (sides.empty()) return false;
  if (sides.size() == 2 && rng.bernoulli(0.5)) std::swap(sides[0], sides[1]);
  for (MapId target_lane : sides) {
    LanePath target(scene.graph, {target_lane, false});
    target.extend_randomly(rng, 200);
    double s_target = target.project_near(d.pose.position(), 0, target.elements()[0].s1).s;
    if (!lane_change_clear(d, target, s_target, scene)) continue;
    start_lane_change(d, std::move(target), s_target);
    claimed.insert(target_lane);
    return true;
  }
  return false;
}

}  // namespace

void read_config(ConfigReader& r, NpcConfig& c) {
  r.get("speed_factor_min", c.speed_factor_min, 0.3, 1.5);
  r.get("speed_factor_max", c.speed_factor_max, c.speed_factor_min, 1.5);
  r.get("lane_change_rate_per_min", c.lane_change_rate_per_min, 0.0, 10.0);
  r.get("cyclist_speed_min", c.cyclist_speed_min, 1.0, 12.0);
  r.get("cyclist_speed_max", c.cyclist_speed_max, c.cyclist_speed_min, 12.0);
  r.finish();
}

VehicleBody draw_vehicle_body(Rng& rng) {
  // Cars, vans/SUVs and trucks with typical European/US dimensions.
  switch (rng.choose({0.72, 0.2, 0.08})) {
    case 0: return {rng.uniform(4.1, 4.9), rng.uniform(1.72, 1.92), rng.uniform(1.4, 1.65)};
    case 1: return {rng.uniform(4.8, 5.6), rng.uniform(1.9, 2.1), rng.uniform(1.75, 2.2)};
    default: return {rng.uniform(6.5, 8.5), rng.uniform(2.3, 2.5), rng.uniform(2.8, 3.6)};
  }
}

Driver make_npc_vehicle(const NpcConfig& config, Rng& rng) {
  Driver d;
  VehicleBody body = draw_vehicle_body(rng);
  d.length = body.length, d.width = body.width, d.height = body.height;
  set_extents(d);
  bool truck = d.length > 6.0;
  d.style.speed_factor = rng.uniform(config.speed_factor_min, config.speed_factor_max);
  d.style.time_headway = rng.uniform(1.0, 1.8);
  d.style.min_gap = rng.uniform(2.0, 3.0);
  d.style.max_accel = truck ? rng.uniform(0.7, 1.1) : rng.uniform(1.2, 2.0);
  d.style.comfort_decel = rng.uniform(2.0, 3.0);
  d.style.lateral_accel = rng.uniform(2.0, 3.0);
  return d;
}

Driver make_cyclist(const NpcConfig& config, Rng& rng) {
  Driver d;
  d.cls = AgentClass::bicycle;
  d.length = rng.uniform(1.6, 1.9), d.width = rng.uniform(0.55, 0.7), d.height = rng.uniform(1.6, 1.85);
  set_extents(d);
  d.style.speed_factor = 1.0;
  d.style.max_speed = rng.uniform(config.cyclist_speed_min, config.cyclist_speed_max);
  d.style.time_headway = 1.0;
  d.style.min_gap = 1.5;
  d.style.max_accel = 1.0;
  d.style.comfort_decel = 2.0;
  d.style.max_decel = 5.0;
  d.style.corridor_margin = 0.2;
  return d;
}

void place_driver(Driver& d, const LaneGraph& graph, MapId lane, double s, double v, Rng& rng) {
  d.path = LanePath(graph, {lane, false});
  d.path.set_keep_right(d.cls == AgentClass::bicycle);
  if (d.cls == AgentClass::bicycle) {
    const Lane* l = graph.map().lane(lane);
    double half_lane = distance_to_ring_boundary(l->polygon, l->baseline.point_at(s));
    d.base_offset = -std::max(0.0, half_lane - kCyclistKerbClearance - d.width / 2);
  }
  d.lateral = LateralProfile(d.base_offset);
  d.s = s;
  d.v = v;
  d.path.extend_randomly(rng, s + lookahead_distance(d) + 150);
  d.pose = offset_pose(d.path, d.lateral, d.s);
}

void npc_decide(Driver& d, const DriverView& view, const JunctionManager& junctions, const TrafficScene& scene,
                const NpcConfig& config, Rng& rng, std::set<MapId>& claimed) {
  SpeedAdvice advice = speed_advice(d);
  double v0 = advice.speed;
  const Leader& l = view.leader;
  bool refused = view.request && junctions.refused(d.id, view.request->connector);
  double a = leader_acceleration(d, view, refused, v0);
  if (advice.braking > 0) a = std::min(a, -advice.braking);
  if (refused) a = std::min(a, idm_acceleration(d.style, d.v, v0, std::max(view.request->distance - 0.5, 0.0), 0, 1.0));
  d.a = std::clamp(a, -d.style.max_decel, d.style.max_accel);

  if (d.lateral.settled(d.s)) d.changing_lane = false;
  bool static_ahead = l.body >= 0 && scene.bodies[size_t(l.body)].is_static;
  if (static_ahead && plan_nudge(d, view, scene, kNpcMaxNudge)) return;
  if (d.cls == AgentClass::bicycle || !d.lateral.settled(d.s)) return;
  // Lane changes: at random, or to get round a static object it cannot nudge past.
  bool stuck = static_ahead && l.gap < 15 && d.blocked_time > 2.0;
  if (stuck || rng.bernoulli(config.lane_change_rate_per_min / 60 * kStepSeconds)) try_lane_change(d, scene, rng, claimed);
}

void npc_advance(Driver& d, Rng& rng) {
  double v_new = d.v + d.a * kStepSeconds;
  double ds = v_new >= 0 ? (d.v + v_new) / 2 * kStepSeconds : d.v * d.v / (2 * -d.a);
  d.v = std::max(0.0, v_new);
  d.s += ds;
  d.blocked_time = d.v < 0.1 ? d.blocked_time + kStepSeconds : 0;
  if (d.path.length() - d.s < lookahead_distance(d) + 60) d.path.extend_randomly(rng, d.s + lookahead_distance(d) + 150);
  double removed = d.path.trim_before(d.s - d.rear - 30);
  d.s -= removed;
  d.lateral.shift(removed);
  d.pose = offset_pose(d.path, d.lateral, d.s);
}

}  // namespace sgdrive
