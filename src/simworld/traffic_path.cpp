#include "simworld/traffic_path.h"

#include <algorithm>
#include <iterator>

#include "common/error.h"

namespace sgdrive {

LaneGraph::LaneGraph(const Map& map) : map_(map) {
  // Prune dead ends: repeatedly drop nodes none of whose successors is still live. What remains
  // are the nodes from which a walk can continue forever (it reaches a cycle).
  std::unordered_map<MapId, int> lane_out, connector_out;
  std::unordered_map<MapId, std::vector<MapId>> connectors_into;  // lane -> connectors entering it
  for (const auto& c : map.lane_connectors) {
    connector_out[c.id] = map.lane(c.entry_lane) ? 1 : 0;
    connectors_into[c.entry_lane].push_back(c.id);
  }
  for (const auto& l : map.lanes) {
    int n = 0;
    for (MapId c : l.successors) n += map.lane_connector(c) && map.lane_connector(c)->turn != TurnType::u_turn;
    lane_out[l.id] = n;
  }
  std::vector<LaneGraphNode> dead;
  for (const auto& [id, n] : lane_out) live_lane_[id] = true;
  for (const auto& [id, n] : connector_out) live_connector_[id] = true;
  for (const auto& l : map.lanes)
    if (lane_out[l.id] == 0) dead.push_back({l.id, false});
  for (const auto& c : map.lane_connectors)
    if (connector_out[c.id] == 0) dead.push_back({c.id, true});
  while (!dead.empty()) {
    LaneGraphNode n = dead.back();
    dead.pop_back();
    if (n.is_connector) {
      if (!live_connector_[n.id]) continue;
      live_connector_[n.id] = false;
      const LaneConnector* c = map.lane_connector(n.id);
      if (c->turn != TurnType::u_turn && map.lane(c->exit_lane) && --lane_out[c->exit_lane] == 0)
        dead.push_back({c->exit_lane, false});
    } else {
      if (!live_lane_[n.id]) continue;
      live_lane_[n.id] = false;
      for (MapId c : connectors_into[n.id])
        if (--connector_out[c] == 0) dead.push_back({c, true});
    }
  }
  for (const auto& l : map.lanes)
    if (live_lane_[l.id]) live_lanes_.push_back(l.id);
}

const Polyline& LaneGraph::baseline(LaneGraphNode n) const {
  return n.is_connector ? map_.lane_connector(n.id)->baseline : map_.lane(n.id)->baseline;
}

double LaneGraph::speed_limit(LaneGraphNode n) const {
  return n.is_connector ? map_.lane_connector(n.id)->speed_limit_mps : map_.lane(n.id)->speed_limit_mps;
}

MapId LaneGraph::block(LaneGraphNode n) const {
  return n.is_connector ? map_.lane_connector(n.id)->roadblock_connector_id : map_.lane(n.id)->roadblock_id;
}

bool LaneGraph::live(LaneGraphNode n) const {
  const auto& table = n.is_connector ? live_connector_ : live_lane_;
  auto it = table.find(n.id);
  return it != table.end() && it->second;
}

std::vector<LaneGraphNode> LaneGraph::successors(LaneGraphNode n) const {
  std::vector<LaneGraphNode> out;
  if (n.is_connector) {
    LaneGraphNode lane{map_.lane_connector(n.id)->entry_lane, false};
    if (live(lane)) out.push_back(lane);
    return out;
  }
  for (MapId id : map_.lane(n.id)->successors) {
    LaneGraphNode c{id, true};
    if (live(c) && map_.lane_connector(id)->turn != TurnType::u_turn) out.push_back(c);
  }
  return out;
}

LanePath::LanePath(const LaneGraph& graph, LaneGraphNode first) : graph_(&graph) { append(first); }

size_t LanePath::element_index(double s) const {
  auto it = std::upper_bound(elements_.begin(), elements_.end(), s,
                             [](double v, const PathElement& e) { return v < e.s1; });
  return it == elements_.end() ? elements_.size() - 1 : size_t(it - elements_.begin());
}

void LanePath::append(LaneGraphNode next) {
  elements_.push_back({next, 0, 0});
  rebuild_line();
}

bool LanePath::append_random(Rng& rng, double straight_weight) {
  std::vector<LaneGraphNode> next = graph_->successors(back().node);
  if (next.empty()) return false;  // only reachable from a start node that is not live
  if (keep_right_) {
    auto into_rightmost = [&](LaneGraphNode n) {
      return !n.is_connector || graph_->map().lane(graph_->map().lane_connector(n.id)->entry_lane)->right_neighbor == kNoId;
    };
    std::vector<LaneGraphNode> right;
    std::copy_if(next.begin(), next.end(), std::back_inserter(right), into_rightmost);
    if (!right.empty()) next = right;
  }
  std::vector<double> weights;
  for (const auto& n : next) {
    bool straight = !n.is_connector || graph_->map().lane_connector(n.id)->turn == TurnType::straight;
    weights.push_back(straight ? straight_weight : 1.0);
  }
  append(next[rng.choose(weights)]);
  return true;
}

void LanePath::extend_randomly(Rng& rng, double min_length, double straight_weight) {
  while (length() < min_length)
    if (!append_random(rng, straight_weight)) return;
}

PolylineProjection LanePath::project_near(Vec2 p, double s_lo, double s_hi) const {
  const auto& pts = line_.points();
  const auto& arc = line_.arc_lengths();
  PolylineProjection best;
  best.distance = 1e300;
  if (pts.size() < 2) return line_.project(p);
  size_t i0 = size_t(std::upper_bound(arc.begin(), arc.end(), s_lo) - arc.begin());
  i0 = i0 > 0 ? i0 - 1 : 0;
  for (size_t i = std::min(i0, pts.size() - 2); i + 1 < pts.size() && arc[i] <= s_hi; ++i) {
    Vec2 a = pts[i], d = pts[i + 1] - a;
    double len2 = dot(d, d);
    if (len2 <= 0) continue;
    double t = std::clamp(dot(p - a, d) / len2, 0.0, 1.0);
    Vec2 q = a + d * t;
    double dist = distance(p, q);
    if (dist < best.distance) best = {arc[i] + t * (arc[i + 1] - arc[i]), dist, cross(d, p - a) / std::sqrt(len2), i, q};
  }
  return best;
}

double LanePath::trim_before(double s) {
  size_t drop = 0;
  while (drop + 1 < elements_.size() && elements_[drop].s1 < s) ++drop;
  if (drop == 0) return 0.0;
  double removed = elements_[drop].s0;
  elements_.erase(elements_.begin(), elements_.begin() + long(drop));
  rebuild_line();
  return removed;
}

void LanePath::rebuild_line() {
  std::vector<Vec2> points;
  double length = 0;
  for (auto& e : elements_) {
    const auto& p = graph_->baseline(e.node).points();
    require(!p.empty(), "lane graph node {} has an empty baseline", e.node.id);
    size_t first = 0;
    if (!points.empty() && distance(points.back(), p[0]) < 1e-6) first = 1;  // shared joint vertex
    if (first == 0 && !points.empty()) length += distance(points.back(), p[0]);
    e.s0 = length;
    for (size_t i = first; i < p.size(); ++i) {
      if (!points.empty()) length += distance(points.back(), p[i]);
      points.push_back(p[i]);
    }
    e.s1 = length;
  }
  line_ = Polyline(std::move(points));
  heading_table_.clear();
  std::vector<double> s_at;
  std::vector<Vec2> p_at;
  sample(-1.0, line_.length() + 2.0, 1.0, s_at, p_at);  // clamped at both ends
  for (size_t k = 1; k + 1 < p_at.size(); ++k) {
    Vec2 d = p_at[k + 1] - p_at[k - 1];
    double h = dot(d, d) > 1e-18 ? std::atan2(d.y, d.x) : line_.heading_at(s_at[k]);
    if (!heading_table_.empty()) h = heading_table_.back() + wrap_angle(h - heading_table_.back());
    heading_table_.push_back(h);
  }
}

void LanePath::sample(double s0, double s1, double step, std::vector<double>& s_out, std::vector<Vec2>& p_out) const {
  s_out.clear(), p_out.clear();
  const auto& pts = line_.points();
  const auto& arc = line_.arc_lengths();
  size_t i = 0;
  for (double s = s0;; s = std::min(s + step, s1)) {
    double c = std::clamp(s, 0.0, line_.length());
    while (i + 2 < pts.size() && arc[i + 1] < c) ++i;
    double len = pts.size() > 1 ? arc[i + 1] - arc[i] : 0;
    Vec2 p = len > 0 ? pts[i] + (pts[i + 1] - pts[i]) * ((c - arc[i]) / len) : pts[i];
    s_out.push_back(s), p_out.push_back(p);
    if (s >= s1) break;
  }
}

double LanePath::unwrapped_heading(double s) const {
  double x = std::clamp(s, 0.0, double(heading_table_.size() - 1));
  size_t k = std::min(size_t(x), heading_table_.size() - 2);
  return heading_table_[k] + (heading_table_[k + 1] - heading_table_[k]) * (x - double(k));
}

double LanePath::heading_at(double s) const { return wrap_angle(unwrapped_heading(s)); }

double LanePath::curvature_at(double s) const {
  double lo = std::max(0.0, s - 2.0), hi = std::min(length(), s + 2.0);
  if (hi - lo < 1e-6) return 0.0;
  return (unwrapped_heading(hi) - unwrapped_heading(lo)) / (hi - lo);
}

double LanePath::speed_limit_at(double s) const { return graph_->speed_limit(element_at(s).node); }

namespace {

// Quintic smootherstep and its derivatives: slope and curvature vanish at both ends, so a ramp
// starts and ends without a jump in lateral acceleration.
double smoothstep(double t) { return t * t * t * (10 + t * (-15 + 6 * t)); }
double smoothstep_slope(double t) { return 30 * t * t * (t - 1) * (t - 1); }
double smoothstep_curvature(double t) { return 60 * t * (2 * t - 1) * (t - 1); }

}  // namespace

void LateralProfile::plan(std::vector<LateralKnot> knots) {
  require(!knots.empty(), "a lateral profile needs at least one knot");
  knots_ = std::move(knots);
}

void LateralProfile::shift(double ds) {
  for (auto& k : knots_) k.s -= ds;
}

double LateralProfile::offset_at(double s) const {
  if (s <= knots_.front().s) return knots_.front().offset;
  for (size_t i = 1; i < knots_.size(); ++i) {
    const auto &a = knots_[i - 1], &b = knots_[i];
    if (s < b.s) return a.offset + (b.offset - a.offset) * smoothstep((s - a.s) / (b.s - a.s));
  }
  return knots_.back().offset;
}

double LateralProfile::slope_at(double s) const {
  for (size_t i = 1; i < knots_.size(); ++i) {
    const auto &a = knots_[i - 1], &b = knots_[i];
    if (s >= a.s && s < b.s) return (b.offset - a.offset) * smoothstep_slope((s - a.s) / (b.s - a.s)) / (b.s - a.s);
  }
  return 0.0;
}

double LateralProfile::curvature_at(double s) const {
  for (size_t i = 1; i < knots_.size(); ++i) {
    const auto &a = knots_[i - 1], &b = knots_[i];
    double len = b.s - a.s;
    if (s >= a.s && s < b.s) return (b.offset - a.offset) * smoothstep_curvature((s - a.s) / len) / (len * len);
  }
  return 0.0;
}

}  // namespace sgdrive
