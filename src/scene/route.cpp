#include "scene/route.h"

#include <algorithm>
#include <limits>
#include <map>
#include <optional>
#include <tuple>

#include "geometry/polygon.h"
#include "scene/ego_vehicle.h"

namespace sgdrive {
namespace {

// PDM-Closed's search depth: the goal is the route block 29 places after the current one.
constexpr size_t kSearchDepth = 30;
// OpenScene's command look-ahead and lateral threshold (navsim.md §1).
constexpr double kCommandLookahead = 20.0;
constexpr double kCommandLateral = 2.0;

struct NodeView {
  const Polyline* baseline;
  const Ring* polygon;
  RouteBlock block;  // the roadblock (lane) or roadblock connector (connector) holding it
};

NodeView view(const Map& map, LaneGraphNode node) {
  if (node.is_connector) {
    const LaneConnector* c = map.lane_connector(node.id);
    return {&c->baseline, &c->polygon, {c->roadblock_connector_id, true}};
  }
  const Lane* l = map.lane(node.id);
  return {&l->baseline, &l->polygon, {l->roadblock_id, false}};
}

std::vector<LaneGraphNode> outgoing(const Map& map, LaneGraphNode node) {
  if (node.is_connector) return {{map.lane_connector(node.id)->entry_lane, false}};
  std::vector<LaneGraphNode> out;
  for (MapId c : map.lane(node.id)->successors) out.push_back({c, true});
  return out;
}

bool same_block(RouteBlock a, RouteBlock b) { return a.id == b.id && a.is_connector == b.is_connector; }

double segment_distance(Vec2 a, Vec2 b, Vec2 p) {
  Vec2 d = b - a;
  double len2 = dot(d, d);
  double t = len2 > 0 ? std::clamp(dot(p - a, d) / len2, 0.0, 1.0) : 0.0;
  return distance(p, a + d * t);
}

bool segments_cross(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  double d1 = cross(b - a, c - a), d2 = cross(b - a, d - a), d3 = cross(d - c, a - c), d4 = cross(d - c, b - c);
  return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0));
}

// Polygon-to-polygon distance (shapely `distance`): 0 when they touch or overlap.
double ring_distance(const Ring& a, const Ring& b) {
  if (a.empty() || b.empty()) return std::numeric_limits<double>::infinity();
  if (point_in_ring(a, b[0]) || point_in_ring(b, a[0])) return 0.0;
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < a.size(); ++i) {
    Vec2 a0 = a[i], a1 = a[(i + 1) % a.size()];
    for (size_t j = 0; j < b.size(); ++j) {
      Vec2 b0 = b[j], b1 = b[(j + 1) % b.size()];
      if (segments_cross(a0, a1, b0, b1)) return 0.0;
      best = std::min({best, segment_distance(a0, a1, b0), segment_distance(a0, a1, b1),
                       segment_distance(b0, b1, a0), segment_distance(b0, b1, a1)});
    }
  }
  return best;
}

// Heading of baseline vertex i as PDM's discrete path stores it: the segment to its successor.
double vertex_heading(const Polyline& line, size_t i) {
  const auto& p = line.points();
  if (p.size() < 2) return 0.0;
  size_t j = std::min(i, p.size() - 2);
  Vec2 d = p[j + 1] - p[j];
  return std::atan2(d.y, d.x);
}

// navsim.md §9 "Starting lane".
LaneGraphNode starting_lane(const Map& map, const std::vector<LaneGraphNode>& lanes, const SE2& rear_axle) {
  const LaneGraphNode* best = nullptr;
  double best_error = std::numeric_limits<double>::infinity();
  for (const auto& node : lanes) {
    NodeView v = view(map, node);
    if (!point_in_ring(*v.polygon, rear_axle.position()) || v.baseline->empty()) continue;
    const auto& pts = v.baseline->points();
    size_t nearest = 0;
    for (size_t i = 1; i < pts.size(); ++i)
      if (distance(pts[i], rear_axle.position()) < distance(pts[nearest], rear_axle.position())) nearest = i;
    double error = std::abs(wrap_angle(vertex_heading(*v.baseline, nearest) - rear_axle.heading));
    if (error < best_error) best_error = error, best = &node;
  }
  if (best) return *best;

  OrientedBox box = ego_vehicle::footprint(rear_axle);
  auto corners = box.corners();
  Ring footprint(corners.begin(), corners.end());
  double closest = std::numeric_limits<double>::infinity();
  LaneGraphNode chosen = lanes.front();
  for (const auto& node : lanes) {
    NodeView v = view(map, node);
    if (point_in_ring(*v.polygon, box.center.position())) return node;
    double d = ring_distance(*v.polygon, footprint);
    if (d < closest) closest = d, chosen = node;
  }
  return chosen;
}

// PDM-Closed's Dijkstra (pdm_planner/utils/graph_search/dijkstra.py), ported with its quirks:
// the start costs 1, parents are keyed by (node, depth), an expanded node is never re-queued, and
// without a goal the cheapest of the deepest expanded nodes ends the path.
class Dijkstra {
 public:
  Dijkstra(const Map& map, const std::vector<LaneGraphNode>& candidates) : map_(map), candidates_(candidates) {}

  std::vector<LaneGraphNode> search(LaneGraphNode start, RouteBlock target, int target_depth) {
    std::vector<Entry> queue{{start, 1.0, 1}};
    std::vector<Entry> expanded;
    parent_[key(start, 1)] = std::nullopt;
    Entry end{start, 1.0, 1};
    bool found = false;
    while (!queue.empty()) {
      size_t idx = 0;
      for (size_t i = 1; i < queue.size(); ++i)
        if (queue[i].dist < queue[idx].dist) idx = i;
      Entry current = queue[idx];
      queue.erase(queue.begin() + long(idx));
      if (current.depth > target_depth) {
        end = current;
        break;
      }
      expanded.push_back(current);
      if (same_block(view(map_, current.node).block, target)) {
        end = current;
        found = true;
        break;
      }
      for (LaneGraphNode next : outgoing(map_, current.node)) {
        if (std::find(candidates_.begin(), candidates_.end(), next) == candidates_.end()) continue;
        double alt = current.dist + view(map_, next).baseline->length();
        auto it = std::find_if(expanded.begin(), expanded.end(), [&](const Entry& e) { return e.node == next; });
        if (it == expanded.end()) {
          parent_[key(next, current.depth + 1)] = current.node;
          queue.push_back({next, alt, current.depth + 1});
        } else if (alt < it->dist) {
          parent_[key(next, current.depth + 1)] = current.node;
          it->dist = alt;
        }
      }
    }
    if (!found) {
      int max_depth = 0;
      for (const auto& e : expanded) max_depth = std::max(max_depth, e.depth);
      const Entry* best = nullptr;
      for (const auto& e : expanded)
        if (e.depth == max_depth && (!best || e.dist < best->dist)) best = &e;
      end = *best;
    }
    return construct_path(end.node, end.depth);
  }

 private:
  struct Entry {
    LaneGraphNode node;
    double dist;
    int depth;
  };
  using Key = std::tuple<MapId, bool, int>;
  static Key key(LaneGraphNode n, int depth) { return {n.id, n.is_connector, depth}; }

  std::vector<LaneGraphNode> construct_path(LaneGraphNode end, int depth) {
    std::vector<LaneGraphNode> path{end};
    for (auto p = parent_.at(key(end, depth)); p; p = parent_.at(key(*p, --depth))) path.push_back(*p);
    std::reverse(path.begin(), path.end());
    return path;
  }

  const Map& map_;
  const std::vector<LaneGraphNode>& candidates_;
  std::map<Key, std::optional<LaneGraphNode>> parent_;
};

}  // namespace

std::vector<RouteBlock> route_blocks(const Map& map, const std::vector<MapId>& roadblock_ids) {
  std::vector<RouteBlock> blocks;
  std::vector<MapId> seen;
  for (MapId id : roadblock_ids) {
    if (std::find(seen.begin(), seen.end(), id) != seen.end()) continue;
    seen.push_back(id);
    if (map.roadblock(id)) blocks.push_back({id, false});
    else if (map.roadblock_connector(id)) blocks.push_back({id, true});
  }
  return blocks;
}

std::vector<LaneGraphNode> route_lanes(const Map& map, const std::vector<RouteBlock>& blocks) {
  std::vector<LaneGraphNode> lanes;
  for (const auto& b : blocks) {
    const auto& ids = b.is_connector ? map.roadblock_connector(b.id)->lane_connector_ids : map.roadblock(b.id)->lane_ids;
    for (MapId id : ids) lanes.push_back({id, b.is_connector});
  }
  return lanes;
}

Polyline route_centerline(const Map& map, const std::vector<MapId>& roadblock_ids, const SE2& rear_axle) {
  // PDM-Closed first corrects the route (navsim.md §9 "Route correction"); simworld routes are
  // connected and loop-free by construction and imported OpenScene routes are used as logged, so
  // the correction is skipped here.
  std::vector<RouteBlock> blocks = route_blocks(map, roadblock_ids);
  std::vector<LaneGraphNode> lanes = route_lanes(map, blocks);
  if (lanes.empty()) return {};
  LaneGraphNode start = starting_lane(map, lanes, rear_axle);
  RouteBlock start_block = view(map, start).block;
  size_t start_idx = 0;  // numpy argmax over a boolean array: 0 when nothing matches
  for (size_t i = 0; i < blocks.size(); ++i)
    if (same_block(blocks[i], start_block)) {
      start_idx = i;
      break;
    }
  size_t window_end = std::min(blocks.size(), start_idx + kSearchDepth);
  std::vector<LaneGraphNode> plan =
      Dijkstra(map, lanes).search(start, blocks[window_end - 1], int(window_end - start_idx));
  std::vector<Vec2> points;
  for (const auto& node : plan) {
    const auto& p = view(map, node).baseline->points();
    points.insert(points.end(), p.begin(), p.end());
  }
  return Polyline(std::move(points));
}

DrivingCommand driving_command(const Polyline& centerline, const SE2& rear_axle) {
  if (centerline.size() < 2) return DrivingCommand::unknown;
  double s = centerline.project(rear_axle.position()).s;
  SE2 here = centerline.pose_at(s);
  Vec2 ahead = here.to_local(centerline.point_at(s + kCommandLookahead));
  if (ahead.y >= kCommandLateral) return DrivingCommand::left;
  if (ahead.y <= -kCommandLateral) return DrivingCommand::right;
  return DrivingCommand::forward;
}

}  // namespace sgdrive
