#include "simworld/traffic_driving.h"

#include <algorithm>
#include <cmath>

namespace sgdrive {
namespace {

// Used where a lane has no speed limit (nuPlan's 0 = unknown): 50 km/h.
constexpr double kDefaultSpeedLimit = 13.9;
// Drivers slow for curves and lower limits ahead at this fraction of their comfortable braking.
constexpr double kPreviewDecelFraction = 0.6;
// Yaw rate kept below NAVSIM's comfort bound of 0.95 rad/s (docs/reference/navsim.md §5 C).
constexpr double kMaxYawRate = 0.8;

double limit_or_default(double limit) { return limit > 0 ? limit : kDefaultSpeedLimit; }

// How far ahead of its stop point a driver starts asking for the right of way: far enough to
// stop comfortably when refused, beyond the decision horizon of the junction manager (a driver
// must never reach its stop point undecided), and always beyond its 15 m decision distance.
double request_distance(const Driver& d) {
  return std::max({d.v * 6.5, d.v * d.v / (2 * 1.5) + d.v + 10, 25.0});
}

}  // namespace

SE2 offset_pose(const LanePath& path, const LateralProfile& lateral, double s) {
  double h = path.heading_at(s);
  Vec2 p = path.point_at(s) + unit(h).perp() * lateral.offset_at(s);
  return {p, wrap_angle(h + std::atan(lateral.slope_at(s)))};
}

double lookahead_distance(const Driver& d) {
  return std::clamp(d.v * 4 + d.v * d.v / (2 * d.style.comfort_decel) + 15, 25.0, 110.0);
}

DriverView sense(const Driver& d, const TrafficScene& scene) {
  DriverView view;
  double s_front = d.s + d.front, look = lookahead_distance(d);
  Corridor corridor{&d.path, &d.lateral, d.s - d.rear, s_front + look, d.width / 2 + d.style.corridor_margin,
                    d.style.corridor_margin, d.id, d.v};
  view.hits = corridor_hits(corridor, scene.bodies, scene.grid);
  view.leader = nearest_ahead(view.hits, s_front);

  const auto& elements = d.path.elements();
  for (size_t i = d.path.element_index(d.s - d.rear); i < elements.size(); ++i) {
    const PathElement& e = elements[i];
    if (e.s0 > s_front + look) break;
    if (!e.node.is_connector) continue;
    double stop_s = e.s0 + scene.rules.rule(e.node.id).stop_offset;
    if (s_front >= stop_s) {
      if (d.s - d.rear <= e.s1) view.occupied.push_back(e.node.id);
      continue;
    }
    double distance = stop_s - s_front;
    if (distance > request_distance(d)) break;
    JunctionRequest r;
    r.driver = d.id;
    r.connector = e.node.id;
    r.distance = distance;
    r.speed = d.v;
    double needed = d.v * d.v / (2 * std::max(distance - 0.5, 0.05));
    r.can_stop = needed <= d.style.comfort_decel * 1.25;
    r.can_stop_hard = needed <= d.style.max_decel;
    r.stopped_time = d.stopped_time;
    // Don't block the box: a slow or standing leader must leave room for us past the exit.
    const Leader& l = view.leader;
    r.exit_clear = !(l.body >= 0 && l.speed < 1.0 && l.s_rear < e.s1 + d.length + 2.0);
    view.request = r;
    break;
  }
  return view;
}

double idm_free(const DriverStyle& style, double v, double v0) {
  return style.max_accel * (1 - std::pow(v / std::max(v0, 0.1), style.accel_exponent));
}

double idm_acceleration(const DriverStyle& style, double v, double v0, double gap, double lead_speed, double min_gap) {
  double desired_gap =
      min_gap + std::max(0.0, v * style.time_headway + v * (v - lead_speed) / (2 * std::sqrt(style.max_accel * style.comfort_decel)));
  double ratio = desired_gap / std::max(gap, 0.01);
  return idm_free(style, v, v0) - style.max_accel * ratio * ratio;
}

double leader_acceleration(const Driver& d, const DriverView& view, bool refused, double v0) {
  const Leader& l = view.leader;
  bool beyond_stop = refused && view.request && l.gap > view.request->distance + 0.5;
  if (l.body < 0 || beyond_stop) return idm_free(d.style, d.v, v0);
  double a = idm_acceleration(d.style, d.v, v0, l.gap, std::max(l.speed, 0.0), d.style.min_gap);
  // Something only grazing the clearance margin (a long vehicle's corner in the next lane) is
  // worth slowing for, not an emergency stop: it comes fully into the band before it matters.
  return l.grazing ? std::max(a, -d.style.comfort_decel) : a;
}

SpeedAdvice speed_advice(const Driver& d) {
  const DriverStyle& st = d.style;
  double brake = kPreviewDecelFraction * st.comfort_decel;
  double horizon = std::min(d.v * d.v / (2 * brake) + 20, 120.0);
  SpeedAdvice advice{st.max_speed, 0.0};
  for (double x = 0; x <= horizon; x += 3.0) {
    double s = d.s + x;
    double v = st.speed_factor * limit_or_default(d.path.speed_limit_at(s));
    double kappa = std::abs(d.path.curvature_at(s)) + std::abs(d.lateral.curvature_at(s));
    if (kappa > 1e-4) v = std::min({v, std::sqrt(st.lateral_accel / kappa), kMaxYawRate / kappa});
    advice.speed = std::min(advice.speed, std::sqrt(v * v + 2 * brake * x));
    if (x > 0 && d.v > v) advice.braking = std::max(advice.braking, (d.v * d.v - v * v) / (2 * x));
  }
  if (advice.braking < brake) advice.braking = 0;  // within the profile: the free-road term copes
  return advice;
}

namespace {

// A detour stays on the driver's own road: the roadblock of the lane (never the oncoming
// lanes) or the intersection of the connector it is on at that point of the path.
bool on_own_road(const Map& map, const LanePath& path, double s, const OrientedBox& box) {
  LaneGraphNode n = path.element_at(s).node;
  const Ring* area = nullptr;
  if (!n.is_connector) {
    area = &map.roadblock(map.lane(n.id)->roadblock_id)->polygon;
  } else {
    const RoadblockConnector* rbc = map.roadblock_connector(map.lane_connector(n.id)->roadblock_connector_id);
    area = rbc && rbc->intersection_id != kNoId ? &map.polygon(MapLayer::intersection, rbc->intersection_id)
                                                : &map.lane_connector(n.id)->polygon;
  }
  auto corners = box.corners();
  return std::all_of(corners.begin(), corners.end(), [&](Vec2 c) { return point_in_ring(*area, c); });
}

}  // namespace

bool plan_nudge(Driver& d, const DriverView& view, const TrafficScene& scene, double max_shift) {
  if (!d.lateral.settled(d.s)) return false;
  double s_front = d.s + d.front;
  // The first static body ahead, and the ones right behind it (a row of cones).
  std::vector<const CorridorHit*> statics;
  for (const auto& h : view.hits)
    if (scene.bodies[size_t(h.body)].is_static && h.s_front > s_front) statics.push_back(&h);
  if (statics.empty()) return false;
  std::sort(statics.begin(), statics.end(), [](auto* a, auto* b) { return a->s_rear < b->s_rear; });
  if (statics[0]->s_rear - s_front > std::max(30.0, d.v * 4)) return false;  // plan when closer
  double base = d.base_offset, half = d.width / 2 + d.style.corridor_margin + 0.15;
  bool pass_left = (statics[0]->lat_lo + statics[0]->lat_hi) / 2 < base;
  double rear = statics[0]->s_rear, front = statics[0]->s_front, shift = base;
  std::vector<int> cluster;
  for (const auto* h : statics) {
    if (h->s_rear > front + 12) break;
    cluster.push_back(h->body);
    front = std::max(front, h->s_front);
    shift = pass_left ? std::max(shift, h->lat_hi + half) : std::min(shift, h->lat_lo - half);
  }
  if (std::abs(shift - base) > max_shift) return false;

  double ramp = std::clamp(d.v * 2.5, 6.0, 30.0);
  double s_in = rear - d.front - 1.0, s_out = front + d.rear + 1.0;
  if (s_in - d.s < 3.0) return false;  // too late to swerve: stop behind it instead
  double start = std::max(d.s, s_in - ramp), end = s_out + ramp;
  LateralProfile trial;
  trial.plan({{start, base}, {s_in, shift}, {s_out, shift}, {end, base}});

  for (double s = start; s <= end; s += 1.5)
    if (!on_own_road(scene.map, d.path, s, d.box_at(offset_pose(d.path, trial, s)))) return false;
  // The shifted band must be free of anything we would not meet in our own band anyway.
  double band = d.width / 2 + d.style.corridor_margin;
  Corridor shifted{&d.path, &trial, d.s - d.rear - 5, end + d.front, band, 0, d.id, d.v};
  for (const auto& h : corridor_hits(shifted, scene.bodies, scene.grid)) {
    if (std::find(cluster.begin(), cluster.end(), h.body) != cluster.end()) continue;
    double centre = (h.s_rear + h.s_front) / 2;
    bool in_own_band = h.lat_hi >= d.lateral.offset_at(centre) - band && h.lat_lo <= d.lateral.offset_at(centre) + band;
    if (!in_own_band || h.speed < -0.5) return false;
  }
  // Oncoming traffic about to reach the detour.
  LateralProfile held(shift);
  Corridor beyond{&d.path, &held, end + d.front, end + d.front + 60, band, 0, d.id, d.v};
  for (const auto& h : corridor_hits(beyond, scene.bodies, scene.grid))
    if (h.speed < -0.5) return false;
  d.lateral = trial;
  return true;
}

bool lane_change_clear(const Driver& d, const LanePath& target, double s_target, const TrafficScene& scene) {
  LateralProfile base(d.base_offset);
  double back = 10 + d.v * 2.5, ahead = 10 + d.v * 1.5;
  // The target path starts at its lane: traffic arriving from the junction behind is not on it.
  if (s_target - d.rear - back < 0) return false;
  Corridor c{&target, &base, s_target - d.rear - back, s_target + d.front + ahead, d.width / 2 + 0.4, 0, d.id, d.v};
  for (const auto& h : corridor_hits(c, scene.bodies, scene.grid)) {
    bool is_static = scene.bodies[size_t(h.body)].is_static;
    if (h.s_front > s_target - d.rear && h.s_rear < s_target + d.front) return false;  // alongside
    if (h.s_rear >= s_target + d.front) {
      double gap = h.s_rear - (s_target + d.front);
      if (gap < d.style.min_gap + d.v * 0.6 + std::max(0.0, d.v - h.speed) * 2.5) return false;
    } else if (!is_static) {
      double gap = (s_target - d.rear) - h.s_front;
      if (gap < 3 + h.speed * 1.2 + std::max(0.0, h.speed - d.v) * 3) return false;
    }
  }
  return true;
}

void start_lane_change(Driver& d, LanePath target, double s_target) {
  double h = target.heading_at(s_target);
  double now = cross(unit(h), d.pose.position() - target.point_at(s_target));
  double length = std::clamp(d.v * 5, 25.0, 70.0);
  d.path = std::move(target);
  d.s = s_target;
  d.lateral.plan({{s_target, now}, {s_target + length, d.base_offset}});
  d.changing_lane = true;
}

}  // namespace sgdrive
