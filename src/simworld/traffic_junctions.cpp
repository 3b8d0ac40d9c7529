#include "simworld/traffic_junctions.h"

#include <algorithm>
#include <numeric>
#include <tuple>

#include "geometry/box.h"
#include "geometry/polygon.h"

namespace sgdrive {
namespace {

// Two connector baselines closer than this carry vehicles that touch (two wide trucks side by
// side need 2.6 m); parallel turns from adjacent lanes stay >= 3.2 m apart.
constexpr double kConflictDistance = 3.0;
// Up to this distance, tight turns can still bring boxes together (a long vehicle's corners
// swing out of its lane): checked with the largest body any driver has.
constexpr double kSweepDistance = 6.0;
constexpr double kLargestLength = 8.5, kLargestWidth = 2.5;

JunctionControl control_of(const Map& map, const LaneConnector& c) {
  if (c.has_traffic_light) return JunctionControl::light;
  JunctionControl control = JunctionControl::none;
  for (MapId id : c.stop_line_ids)
    for (const auto& line : map.stop_lines)
      if (line.id == id) {
        if (line.type == StopLineType::stop_sign) return JunctionControl::stop_sign;
        if (line.type == StopLineType::yield) control = JunctionControl::yield_sign;
      }
  return control;
}

// The stop line's near edge projected on the exit lane, relative to the lane's end.
double stop_offset_of(const Map& map, const LaneConnector& c) {
  const Lane* exit = map.lane(c.exit_lane);
  double offset = 0;
  for (MapId id : c.stop_line_ids)
    for (const auto& line : map.stop_lines)
      if (line.id == id)
        for (Vec2 p : line.polygon) offset = std::min(offset, exit->baseline.project(p).s - exit->baseline.length());
  return std::max(offset, -15.0);  // a stop line far up the lane is not this connector's
}

// Smallest distance from a vertex of `a` to a segment of `b`, compared squared.
double vertex_to_line_distance2(const Polyline& a, const Polyline& b) {
  const auto& q = b.points();
  double best = 1e300;
  for (Vec2 p : a.points())
    for (size_t i = 0; i + 1 < q.size(); ++i) {
      Vec2 d = q[i + 1] - q[i];
      double len2 = dot(d, d);
      double t = len2 > 0 ? std::clamp(dot(p - q[i], d) / len2, 0.0, 1.0) : 0.0;
      Vec2 r = p - (q[i] + d * t);
      best = std::min(best, dot(r, r));
    }
  return best;
}

double baseline_distance(const Polyline& a, const Polyline& b) {
  return std::sqrt(std::min(vertex_to_line_distance2(a, b), vertex_to_line_distance2(b, a)));
}

std::vector<OrientedBox> swept_boxes(const Polyline& line) {
  std::vector<OrientedBox> boxes;
  for (double s = 0; s <= line.length(); s += 1.0) {
    Vec2 chord = line.point_at(s + 1) - line.point_at(s - 1);  // smoother than one short segment
    boxes.push_back({SE2(line.point_at(s), std::atan2(chord.y, chord.x)), kLargestLength, kLargestWidth});
  }
  return boxes;
}

bool paths_conflict(const Polyline& a, const Polyline& b) {
  double d = baseline_distance(a, b);
  if (d < kConflictDistance) return true;
  if (d >= kSweepDistance) return false;
  auto boxes_a = swept_boxes(a), boxes_b = swept_boxes(b);
  for (const auto& x : boxes_a)
    for (const auto& y : boxes_b)
      if (distance(x.center.position(), y.center.position()) < kLargestLength + kLargestWidth && x.overlaps(y)) return true;
  return false;
}

// Lower rank has priority: lights and unmarked approaches over stop and yield signs.
int rank(JunctionControl c) { return c == JunctionControl::stop_sign || c == JunctionControl::yield_sign ? 1 : 0; }

bool yields(const LaneConnector& a, JunctionControl ca, const LaneConnector& b, JunctionControl cb,
            const TrafficLights& lights) {
  if (rank(ca) != rank(cb)) return rank(ca) > rank(cb);
  // Both signalised in different phases: the lights separate them.
  if (ca == JunctionControl::light && cb == JunctionControl::light && !lights.same_phase(a.id, b.id)) return false;
  return a.turn == TurnType::left && b.turn != TurnType::left;
}

}  // namespace

JunctionRules::JunctionRules(const Map& map, const TrafficLights& lights) {
  std::map<MapId, std::vector<const LaneConnector*>> by_intersection;
  for (const auto& c : map.lane_connectors) {
    ConnectorRule& r = rules_[c.id];
    r.control = control_of(map, c);
    r.stop_offset = stop_offset_of(map, c);
    const RoadblockConnector* rbc = map.roadblock_connector(c.roadblock_connector_id);
    MapId key = rbc && rbc->intersection_id != kNoId ? rbc->intersection_id : -c.roadblock_connector_id - 2;
    by_intersection[key].push_back(&c);
  }
  for (const auto& [key, connectors] : by_intersection) {
    std::vector<Bounds> bounds;
    for (const auto* c : connectors) bounds.push_back(bounds_of(c->baseline.points()));
    for (size_t i = 0; i < connectors.size(); ++i)
      for (size_t j = i + 1; j < connectors.size(); ++j) {
        const LaneConnector &a = *connectors[i], &b = *connectors[j];
        if (a.exit_lane == b.exit_lane) continue;  // diverging: the follower sees the leader
        const Bounds& g = bounds[i];
        Bounds grown{g.min_x - kSweepDistance, g.min_y - kSweepDistance, g.max_x + kSweepDistance, g.max_y + kSweepDistance};
        if (!grown.intersects(bounds[j]) || !paths_conflict(a.baseline, b.baseline)) continue;
        ConnectorRule &ra = rules_[a.id], &rb = rules_[b.id];
        ra.conflicts.push_back(b.id);
        rb.conflicts.push_back(a.id);
        if (yields(a, ra.control, b, rb.control, lights)) ra.yields_to.push_back(b.id);
        else if (yields(b, rb.control, a, ra.control, lights)) rb.yields_to.push_back(a.id);
      }
  }
}

bool JunctionManager::light_allows(const JunctionRequest& r, double t) const {
  switch (lights_.state(r.connector, t)) {
    case TrafficLightState::yellow: return !r.can_stop;
    case TrafficLightState::red: return !r.can_stop_hard;
    default: return true;
  }
}

bool JunctionManager::within_horizon(const JunctionRequest& r) const {
  return r.distance <= timing_.decision_distance || r.distance / std::max(r.speed, 1.0) <= timing_.decision_horizon_s;
}

void JunctionManager::update(double t, const std::vector<std::pair<int, MapId>>& occupied,
                             const std::vector<JunctionRequest>& requests) {
  std::multimap<MapId, int> reserved;  // connector -> driver
  for (const auto& [driver, connector] : occupied) reserved.insert({connector, driver});
  std::multimap<MapId, size_t> requests_on;
  std::map<std::pair<int, MapId>, double> first;
  for (size_t i = 0; i < requests.size(); ++i) {
    auto k = std::make_pair(requests[i].driver, requests[i].connector);
    auto it = first_request_.find(k);
    first[k] = it == first_request_.end() ? t : it->second;
    requests_on.insert({requests[i].connector, i});
  }
  std::vector<size_t> order(requests.size());
  std::iota(order.begin(), order.end(), 0);
  // Standing grants first (they are commitments), then first come, first served.
  auto key = [&](size_t i) {
    const JunctionRequest& r = requests[i];
    return std::make_tuple(!grants_.count({r.driver, r.connector}), first[{r.driver, r.connector}], r.driver);
  };
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return key(a) < key(b); });

  auto reserved_by_other = [&](MapId connector, int driver) {
    auto [lo, hi] = reserved.equal_range(connector);
    return std::any_of(lo, hi, [&](const auto& e) { return e.second != driver; });
  };
  std::set<std::pair<int, MapId>> grants, refusals;
  // A priority driver already refused this step stops and is no threat.
  auto priority_arriving = [&](MapId connector, int driver) {
    auto [lo, hi] = requests_on.equal_range(connector);
    return std::any_of(lo, hi, [&](const auto& e) {
      const JunctionRequest& q = requests[e.second];
      return q.driver != driver && light_allows(q, t) && within_horizon(q) && !refusals.count({q.driver, q.connector});
    });
  };

  for (size_t i : order) {
    const JunctionRequest& r = requests[i];
    if (!within_horizon(r)) continue;
    const ConnectorRule& rule = rules_.rule(r.connector);
    bool sticky = grants_.count({r.driver, r.connector}) > 0;
    bool ok = light_allows(r, t);
    // Once granted, a driver that can no longer stop comfortably keeps going.
    ok = ok && (r.exit_clear || (sticky && !r.can_stop));
    ok = ok && (sticky || rule.control != JunctionControl::stop_sign || r.stopped_time >= timing_.stop_sign_wait_s);
    for (MapId c : rule.conflicts) ok = ok && !reserved_by_other(c, r.driver);
    if (!sticky)
      for (MapId c : rule.yields_to) ok = ok && !priority_arriving(c, r.driver);
    if (!ok) {
      refusals.insert({r.driver, r.connector});
      continue;
    }
    grants.insert({r.driver, r.connector});
    reserved.insert({r.connector, r.driver});
  }
  grants_ = std::move(grants);
  refusals_ = std::move(refusals);
  first_request_ = std::move(first);
}

}  // namespace sgdrive
