#include "simworld/traffic_pedestrians.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "geometry/polygon.h"

namespace sgdrive {
namespace {

constexpr double kProbeStep = 0.2;        // walkway search across the kerb, m
constexpr double kProbeReach = 6.0;
constexpr double kMinSidewalk = 6.0;      // shorter walkway pieces are dropped, m
constexpr double kCrosswalkReach = 6.0;   // a walkway end this close to a crosswalk end may cross
constexpr double kCornerReach = 10.0;     // walkway ends this close are joined around corners
constexpr double kJoinReach = 8.0;        // after crossing, the walkway must be this close
constexpr double kPedestrianDecel = 2.0;  // braking a pedestrian counts on from drivers, m/s^2

bool inside(const Map& map, Vec2 p, MapLayer layer) { return !map.containing(p, layer).empty(); }

double segment_distance(Vec2 a, Vec2 b, Vec2 p) {
  Vec2 d = b - a;
  double len2 = dot(d, d);
  double t = len2 > 0 ? std::clamp(dot(p - a, d) / len2, 0.0, 1.0) : 0.0;
  return distance(p, a + d * t);
}

// Offset from a lane's baseline to the middle of the walkway beyond its edge on one side
// (normal_sign -1: right, +1: left); 0 when the kerb there has no walkway (e.g. another lane).
double walkway_offset(const Map& map, const Lane& lane, int normal_sign) {
  double s = lane.baseline.length() / 2;
  SE2 at = lane.baseline.pose_at(s);
  Vec2 n = at.left() * normal_sign;
  double half = distance_to_ring_boundary(lane.polygon, at.position());
  double first = -1, last = -1;
  for (double k = kProbeStep; k <= kProbeReach; k += kProbeStep) {
    Vec2 q = at.position() + n * (half + k);
    if (inside(map, q, MapLayer::lane) || inside(map, q, MapLayer::lane_connector)) return 0;
    bool in_walkway = inside(map, q, MapLayer::walkway);
    if (in_walkway && first < 0) first = k;
    if (in_walkway) last = k;
    if (!in_walkway && first >= 0) break;
  }
  return first < 0 ? 0 : half + (first + last) / 2;
}

// The pieces of `line` whose vertices lie in walkways.
std::vector<Polyline> walkway_runs(const Map& map, const Polyline& line) {
  std::vector<Polyline> runs;
  std::vector<Vec2> run;
  auto flush = [&] {
    Polyline p(run);
    if (p.size() >= 2 && p.length() >= kMinSidewalk) runs.push_back(std::move(p));
    run.clear();
  };
  for (Vec2 v : line.points()) {
    if (inside(map, v, MapLayer::walkway)) run.push_back(v);
    else flush();
  }
  flush();
  return runs;
}

Pedestrian::Leg straight_leg(Vec2 from, Vec2 to) {
  Pedestrian::Leg leg;
  leg.line = Polyline({from, to});
  return leg;
}

Pedestrian::Leg sidewalk_leg(const PedestrianNetwork& net, int index, double s, int direction) {
  const Polyline& line = net.sidewalks()[size_t(index)].line;
  Pedestrian::Leg leg;
  leg.line = direction > 0 ? line.slice(s, line.length()) : line.slice(0, s).reversed();
  leg.sidewalk = index;
  leg.direction = direction;
  return leg;
}

// Arc length on the sidewalk where a sidewalk leg currently is.
double sidewalk_s(const PedestrianNetwork& net, const Pedestrian::Leg& leg, double s_on_leg) {
  double length = net.sidewalks()[size_t(leg.sidewalk)].line.length();
  double start = leg.direction > 0 ? length - leg.line.length() : leg.line.length();
  return leg.direction > 0 ? start + s_on_leg : start - s_on_leg;
}

bool clear_of_roads(const Map& map, Vec2 a, Vec2 b) {
  double length = distance(a, b);
  for (double x = 0; x <= length; x += 0.5) {
    Vec2 q = a + (b - a) * (length > 0 ? x / length : 0);
    if (inside(map, q, MapLayer::roadblock) || inside(map, q, MapLayer::intersection)) return false;
  }
  return true;
}

// Joins the nearest walkway reachable without setting foot on a road (after a crossing, or
// giving up on one); false when none is close.
bool join_sidewalk(Pedestrian& p, const PedestrianWorld& world, Rng& rng) {
  const PedestrianNetwork& net = world.network;
  int best = -1;
  PolylineProjection best_pr;
  best_pr.distance = kJoinReach;
  for (size_t i = 0; i < net.sidewalks().size(); ++i) {
    PolylineProjection pr = net.sidewalks()[i].line.project(p.position);
    if (pr.distance < best_pr.distance && clear_of_roads(world.map, p.position, pr.point)) best = int(i), best_pr = pr;
  }
  if (best < 0) return false;
  double length = net.sidewalks()[size_t(best)].line.length();
  int direction = rng.uniform() * length < length - best_pr.s ? 1 : -1;  // the longer way is likelier
  if (best_pr.distance > 0.05) p.legs.push_back(straight_leg(p.position, best_pr.point));
  p.legs.push_back(sidewalk_leg(net, best, best_pr.s, direction));
  return true;
}

// At the end of a walkway: cross, turn the corner onto another walkway, or turn back.
void plan_after_sidewalk(Pedestrian& p, const Pedestrian::Leg& done, const PedestrianWorld& world,
                         const PedestrianConfig& config, Rng& rng) {
  const PedestrianNetwork& net = world.network;
  std::vector<std::pair<int, bool>> crossings;  // crossing, starting from its end b
  for (size_t i = 0; i < net.crossings().size(); ++i) {
    const Crossing& c = net.crossings()[i];
    bool from_b = distance(c.b, p.position) < distance(c.a, p.position);
    Vec2 start = from_b ? c.b : c.a;
    if (distance(start, p.position) < kCrosswalkReach && clear_of_roads(world.map, p.position, start))
      crossings.push_back({int(i), from_b});
  }
  if (!crossings.empty() && rng.bernoulli(config.crossing_probability)) {
    auto [index, from_b] = crossings[size_t(rng.integer(0, int64_t(crossings.size()) - 1))];
    const Crossing& c = net.crossings()[size_t(index)];
    Vec2 start = from_b ? c.b : c.a, end = from_b ? c.a : c.b;
    p.legs.push_back(straight_leg(p.position, start));
    Pedestrian::Leg cross = straight_leg(start, end);
    cross.crossing = index;
    cross.needs_clearance = true;
    p.legs.push_back(cross);
    return;
  }
  std::vector<std::pair<int, bool>> corners;  // sidewalk, joining at its end (walk backwards)
  for (size_t i = 0; i < net.sidewalks().size(); ++i) {
    if (int(i) == done.sidewalk) continue;
    const Polyline& line = net.sidewalks()[i].line;
    for (bool at_end : {false, true}) {
      Vec2 joint = at_end ? line.back() : line.front();
      if (distance(joint, p.position) < kCornerReach && clear_of_roads(world.map, p.position, joint))
        corners.push_back({int(i), at_end});
    }
  }
  if (!corners.empty()) {
    auto [index, at_end] = corners[size_t(rng.integer(0, int64_t(corners.size()) - 1))];
    const Polyline& line = net.sidewalks()[size_t(index)].line;
    p.legs.push_back(straight_leg(p.position, at_end ? line.back() : line.front()));
    p.legs.push_back(sidewalk_leg(net, index, at_end ? line.length() : 0, at_end ? -1 : 1));
    return;
  }
  const Polyline& line = net.sidewalks()[size_t(done.sidewalk)].line;
  p.legs.push_back(sidewalk_leg(net, done.sidewalk, done.direction > 0 ? line.length() : 0, -done.direction));
}

// What follows a finished leg when nothing is queued: walkway ends branch; after a crossing or a
// join the pedestrian continues on the nearest walkway, or goes back across if there is none.
void plan_next(Pedestrian& p, const Pedestrian::Leg& done, const PedestrianWorld& world, const PedestrianConfig& config,
               Rng& rng) {
  if (done.sidewalk >= 0) return plan_after_sidewalk(p, done, world, config, rng);
  if (join_sidewalk(p, world, rng)) return;
  Pedestrian::Leg back = straight_leg(done.line.back(), done.line.front());
  back.crossing = done.crossing;
  back.jaywalk = done.jaywalk;
  back.needs_clearance = done.crossing >= 0 || done.jaywalk;
  p.legs.push_back(back);
}

// A straight line across the road from the walkway, ending in the walkway on the far side.
bool plan_jaywalk(Pedestrian& p, const PedestrianWorld& world) {
  const Pedestrian::Leg& leg = p.legs.front();
  const Sidewalk& walk = world.network.sidewalks()[size_t(leg.sidewalk)];
  double s = sidewalk_s(world.network, leg, p.s);
  Vec2 across = unit(walk.line.heading_at(s)).perp() * double(walk.road_side);
  bool on_road = false;
  for (double x = 0.5; x <= 40; x += 0.5) {
    Vec2 q = p.position + across * x;
    if (inside(world.map, q, MapLayer::intersection) || inside(world.map, q, MapLayer::crosswalk)) return false;
    if (inside(world.map, q, MapLayer::roadblock)) on_road = true;
    else if (on_road && inside(world.map, q, MapLayer::walkway)) {
      Pedestrian::Leg cross = straight_leg(p.position, q + across * 0.8);
      cross.jaywalk = true;
      cross.needs_clearance = true;
      p.legs.clear();
      p.legs.push_back(cross);
      p.s = 0;
      return true;
    }
  }
  return false;
}

// Safe to start across: the crossed approaches stay red long enough and no driver is too close
// to stop before the crossing (or standing on it).
bool crossing_clear(const Pedestrian& p, const Pedestrian::Leg& leg, const PedestrianWorld& world) {
  Vec2 a = leg.line.front(), b = leg.line.back();
  double duration = leg.line.length() / p.speed;
  if (leg.crossing >= 0)
    for (MapId c : world.network.crossings()[size_t(leg.crossing)].signals)
      if (world.lights.state(c, world.t) != TrafficLightState::red || world.lights.time_until_green(c, world.t) < duration + 2)
        return false;
  for (const Driver& d : world.drivers) {
    if (segment_distance(a, b, d.pose.position()) > 150) continue;
    if (segment_distance(a, b, d.box().center.position()) < d.length / 2 + 1.0) return false;
    double zone = d.v * d.v / (2 * kPedestrianDecel) + d.v * 2.0 + (d.v > 0.5 ? 3.0 : 0.5);
    for (double x = 0; x <= zone; x += 1.5)
      if (segment_distance(a, b, offset_pose(d.path, d.lateral, d.s + d.front + x).position()) < d.width / 2 + 1.2)
        return false;
  }
  return true;
}

bool path_blocked(const Pedestrian& p, Vec2 direction, const PedestrianWorld& world) {
  OrientedBox probe{SE2(p.position + direction * 0.7, std::atan2(direction.y, direction.x)), 0.8, 0.8};
  Bounds area;
  for (Vec2 c : probe.corners()) area.extend(c);
  std::vector<int> near;
  world.grid.query(area, near);  // duplicates are harmless here
  for (int i : near) {
    const Body& b = world.bodies[size_t(i)];
    if (b.cls != AgentClass::pedestrian && probe.overlaps(b.box)) return true;
  }
  return false;
}

void face(Pedestrian& p, const Pedestrian::Leg& leg, double s) {
  p.position = leg.line.point_at(s);
  if (leg.line.length() > 1e-6) p.heading = leg.line.heading_at(s);
}

}  // namespace

void read_config(ConfigReader& r, PedestrianConfig& c) {
  r.get("crossing_probability", c.crossing_probability, 0.0, 1.0);
  r.get("jaywalk_rate_per_min", c.jaywalk_rate_per_min, 0.0, 10.0);
  r.finish();
}

PedestrianNetwork::PedestrianNetwork(const Map& map) {
  for (const auto& rb : map.roadblocks) {
    if (rb.lane_ids.empty()) continue;
    for (int normal_sign : {-1, 1}) {
      const Lane* lane = map.lane(normal_sign < 0 ? rb.lane_ids.back() : rb.lane_ids.front());
      double offset = walkway_offset(map, *lane, normal_sign);
      if (offset <= 0) continue;
      for (auto& run : walkway_runs(map, lane->baseline.offset(normal_sign * offset)))
        sidewalks_.push_back({std::move(run), -normal_sign});
    }
  }
  for (const auto& cw : map.crosswalks) {
    if (cw.polygon.size() < 3) continue;
    Vec2 c;
    for (Vec2 v : cw.polygon) c += v / double(cw.polygon.size());
    std::vector<MapId> near = map.proximal(c, 3.0, MapLayer::lane);
    if (near.empty()) continue;
    const Lane* lane = map.lane(near.front());
    Vec2 n = unit(lane->baseline.heading_at(lane->baseline.project(c).s)).perp();
    double lo = 1e300, hi = -1e300;
    for (Vec2 v : cw.polygon) lo = std::min(lo, dot(v - c, n)), hi = std::max(hi, dot(v - c, n));
    Crossing crossing{cw.id, c + n * (lo - 1.0), c + n * (hi + 1.0), {}};
    // The crossed roadblocks, and the intersection the crosswalk belongs to.
    std::set<MapId> crossed;
    for (double x = lo; x <= hi; x += 0.5)
      for (MapId l : map.containing(c + n * x, MapLayer::lane)) crossed.insert(map.lane(l)->roadblock_id);
    MapId junction = kNoId;
    double nearest = 20.0;
    for (MapId id : map.proximal(c, 20.0, MapLayer::intersection)) {
      const Ring& ring = map.polygon(MapLayer::intersection, id);
      double d = point_in_ring(ring, c) ? 0 : distance_to_ring_boundary(ring, c);
      if (d < nearest) nearest = d, junction = id;
    }
    for (const auto& lc : map.lane_connectors) {
      if (!lc.has_traffic_light || junction == kNoId) continue;
      const RoadblockConnector* rbc = map.roadblock_connector(lc.roadblock_connector_id);
      if (rbc && rbc->intersection_id == junction && crossed.count(map.lane(lc.exit_lane)->roadblock_id))
        crossing.signals.push_back(lc.id);
    }
    crossings_.push_back(std::move(crossing));
  }
}

double PedestrianNetwork::total_length() const {
  double total = 0;
  for (const auto& s : sidewalks_) total += s.line.length();
  return total;
}

Pedestrian make_pedestrian(const PedestrianNetwork& network, int index, double s, Rng& rng) {
  Pedestrian p;
  p.length = rng.uniform(0.45, 0.65);
  p.width = rng.uniform(0.55, 0.7);
  p.height = rng.uniform(1.55, 1.9);
  p.speed = rng.uniform(1.0, 1.5);
  p.legs.push_back(sidewalk_leg(network, index, s, rng.bernoulli(0.5) ? 1 : -1));
  face(p, p.legs.front(), 0);
  return p;
}

void step_pedestrian(Pedestrian& p, const PedestrianWorld& world, const PedestrianConfig& config, Rng& rng) {
  const PedestrianNetwork& net = world.network;
  p.velocity = {};
  Pedestrian::Leg& leg = p.legs.front();
  if (leg.needs_clearance) {
    if (!crossing_clear(p, leg, world)) {
      p.waited += kStepSeconds;
      // Jaywalkers give up quickly; at crosswalks people wait for a long red.
      if (p.waited > (leg.jaywalk ? 10.0 : 90.0)) {
        p.legs.clear();
        p.waited = 0;
        if (!join_sidewalk(p, world, rng)) p.legs.push_back(straight_leg(p.position, p.position));
        p.s = 0;
      }
      return;
    }
    leg.needs_clearance = false;
    p.waited = 0;
  }
  Vec2 direction = leg.line.length() > 1e-6 ? unit(leg.line.heading_at(p.s)) : unit(p.heading);
  if (path_blocked(p, direction, world)) {
    p.blocked += kStepSeconds;
    if (p.blocked > 5.0 && leg.sidewalk >= 0) {  // turn back rather than wait for a parked car
      double s = sidewalk_s(net, leg, p.s);
      int index = leg.sidewalk, dir = -leg.direction;
      p.legs.clear();
      p.legs.push_back(sidewalk_leg(net, index, s, dir));
      p.s = 0;
      p.blocked = 0;
    }
    return;
  }
  p.blocked = 0;
  if (leg.sidewalk >= 0 && rng.bernoulli(config.jaywalk_rate_per_min / 60 * kStepSeconds) && plan_jaywalk(p, world)) return;

  p.s += p.speed * kStepSeconds;
  // A few legs may end within one step (zero-length joins); more means nowhere to go.
  for (int hops = 0; hops < 4 && p.s >= p.legs.front().line.length(); ++hops) {
    p.s -= p.legs.front().line.length();
    Pedestrian::Leg done = p.legs.front();
    p.legs.pop_front();
    if (p.legs.empty()) plan_next(p, done, world, config, rng);
    if (p.legs.front().needs_clearance) {
      p.s = 0;
      break;
    }
  }
  p.s = std::min(p.s, p.legs.front().line.length());
  face(p, p.legs.front(), p.s);
  if (!p.legs.front().needs_clearance) p.velocity = unit(p.heading) * p.speed;
}

}  // namespace sgdrive
