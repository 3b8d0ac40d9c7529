#include "scene/route.h"

#include <algorithm>
#include <deque>
#include <limits>
#include <map>
#include <optional>

#include "geometry/geos.h"
#include "geometry/polygon.h"
#include "scene/ego_vehicle.h"

namespace sgdrive {
namespace {

// PDM-Closed's search depths (docs/reference/navsim.md §9): the centerline's goal is the route block 29 places
// after the current one; the route correction searches 15 blocks back and 30 forward.
constexpr size_t kCenterlineDepth = 30;
constexpr int kBackwardSearchDepth = 15;
constexpr int kForwardSearchDepth = 30;
// A starting-block candidate (§9): within 1 m of the rear axle, with a lane vertex closer than
// 3 m whose heading differs by less than π/4.
constexpr double kCandidateRadius = 1.0;
constexpr double kCandidateDisplacement = 3.0;
constexpr double kCandidateHeading = M_PI / 4;
constexpr double kLoopOverlapArea = 1.0;  // m² of two connectors' overlap that marks a loop
// OpenScene's command look-ahead and lateral threshold (docs/reference/navsim.md §1).
constexpr double kCommandLookahead = 20.0;
constexpr double kCommandLateral = 2.0;

const Polyline& baseline(const Map& map, LaneGraphNode node) {
  return node.is_connector ? map.lane_connector(node.id)->baseline : map.lane(node.id)->baseline;
}

const Ring& polygon(const Map& map, LaneGraphNode node) {
  return map.polygon(node.is_connector ? MapLayer::lane_connector : MapLayer::lane, node.id);
}

RouteBlock block_of(const Map& map, LaneGraphNode node) {
  if (node.is_connector) return {map.lane_connector(node.id)->roadblock_connector_id, true};
  return {map.lane(node.id)->roadblock_id, false};
}

std::vector<LaneGraphNode> interior_lanes(const Map& map, RouteBlock block) {
  std::vector<LaneGraphNode> lanes;
  const auto& ids =
      block.is_connector ? map.roadblock_connector(block.id)->lane_connector_ids : map.roadblock(block.id)->lane_ids;
  for (MapId id : ids) lanes.push_back({id, block.is_connector});
  return lanes;
}

std::vector<LaneGraphNode> outgoing(const Map& map, LaneGraphNode node) {
  if (node.is_connector) return {{map.lane_connector(node.id)->entry_lane, false}};
  std::vector<LaneGraphNode> out;
  for (MapId c : map.lane(node.id)->successors) out.push_back({c, true});
  return out;
}

// The roadblock graph's edges: a roadblock leads to its connectors, a connector to its roadblock.
std::vector<RouteBlock> neighbours(const Map& map, RouteBlock block, bool forward) {
  if (block.is_connector) {
    const RoadblockConnector* c = map.roadblock_connector(block.id);
    const MapId id = forward ? c->to_roadblock : c->from_roadblock;
    if (id == kNoId) return {};
    return {{id, false}};
  }
  std::vector<RouteBlock> out;
  const Roadblock* r = map.roadblock(block.id);
  for (MapId id : forward ? r->successors : r->predecessors) out.push_back({id, true});
  return out;
}

const Ring& block_polygon(const Map& map, RouteBlock block) {
  return map.polygon(block.is_connector ? MapLayer::roadblock_connector : MapLayer::roadblock, block.id);
}

template <typename T>
bool contains(const std::vector<T>& items, const T& item) {
  return std::find(items.begin(), items.end(), item) != items.end();
}

// The index of the first smallest value (numpy's argmin).
size_t argmin(const std::vector<double>& values) {
  return size_t(std::min_element(values.begin(), values.end()) - values.begin());
}

// The baseline vertex nearest to p and its distance (numpy: sqrt of the summed squares, first on
// ties), with the heading nuPlan's discrete path gives that vertex.
struct NearestVertex {
  double distance = std::numeric_limits<double>::infinity();
  double heading = 0;
};
NearestVertex nearest_vertex(const Polyline& line, Vec2 p) {
  const std::vector<SE2> states = discrete_states(line);
  NearestVertex best;
  for (const SE2& s : states) {
    const double dx = s.x - p.x, dy = s.y - p.y, d = std::sqrt(dx * dx + dy * dy);
    if (d < best.distance) best = {d, s.heading};
  }
  return best;
}

// §9 route correction, step 0: the block the ego starts in, and the other candidates.
struct StartingBlocks {
  RouteBlock best;
  std::vector<RouteBlock> candidates;
};

std::vector<RouteBlock> blocks_near(const Map& map, Vec2 p) {
  std::vector<RouteBlock> near;
  for (MapId id : map.proximal(p, kCandidateRadius, MapLayer::roadblock)) near.push_back({id, false});
  for (MapId id : map.proximal(p, kCandidateRadius, MapLayer::roadblock_connector)) near.push_back({id, true});
  if (!near.empty()) return near;
  // Nothing within 1 m: the nearest roadblock and the nearest roadblock connector.
  for (MapLayer layer : {MapLayer::roadblock, MapLayer::roadblock_connector}) {
    const bool is_connector = layer == MapLayer::roadblock_connector;
    const size_t n = map.size(layer);
    Geometry point = Geometry::point(p);
    std::optional<RouteBlock> nearest;
    double nearest_distance = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < n; ++i) {
      const MapId id = is_connector ? map.roadblock_connectors[i].id : map.roadblocks[i].id;
      const Ring& ring = map.polygon(layer, id);
      if (ring.size() < 3) continue;
      const double d = Geometry::polygon(ring).distance(point);
      if (d < nearest_distance) nearest_distance = d, nearest = RouteBlock{id, is_connector};
    }
    if (nearest) near.push_back(*nearest);
  }
  return near;
}

std::optional<StartingBlocks> starting_blocks(const Map& map, const std::vector<RouteBlock>& route, const SE2& rear_axle) {
  const std::vector<RouteBlock> near = blocks_near(map, rear_axle.position());
  if (near.empty()) return std::nullopt;
  std::vector<RouteBlock> on_route, off_route;
  std::vector<double> on_route_errors, off_route_errors, block_errors;
  for (RouteBlock block : near) {
    double block_error = std::numeric_limits<double>::infinity();
    for (LaneGraphNode lane : interior_lanes(map, block)) {
      const NearestVertex v = nearest_vertex(baseline(map, lane), rear_axle.position());
      const double heading_error = std::abs(wrap_angle(v.heading - rear_axle.heading));
      block_error = std::min(block_error, v.distance);
      if (heading_error < kCandidateHeading && v.distance < kCandidateDisplacement) {
        // One entry per qualifying lane, as NAVSIM appends them.
        (contains(route, block) ? on_route : off_route).push_back(block);
        (contains(route, block) ? on_route_errors : off_route_errors).push_back(v.distance);
      }
    }
    block_errors.push_back(block_error);
  }
  if (!on_route.empty()) return StartingBlocks{on_route[argmin(on_route_errors)], on_route};
  if (!off_route.empty()) return StartingBlocks{off_route[argmin(off_route_errors)], off_route};
  return StartingBlocks{near[argmin(block_errors)], near};
}

// PDM-Closed's breadth-first search over the roadblock graph (bfs_roadblock.py), ported with its
// bookkeeping: depth advances at a level marker, parents are keyed by (block, depth) and the last
// one queued at a depth wins, the goal is tested when a block is dequeued. The path runs from the
// start to the goal when searching forward, from the goal back to the start when not.
std::optional<std::vector<RouteBlock>> breadth_first(const Map& map, RouteBlock start,
                                                     const std::vector<RouteBlock>& targets, int max_depth,
                                                     bool forward) {
  std::deque<std::optional<RouteBlock>> queue{start, std::nullopt};
  std::map<std::tuple<MapId, bool, int>, std::optional<RouteBlock>> parent;
  auto key = [](RouteBlock b, int depth) { return std::make_tuple(b.id, b.is_connector, depth); };
  parent[key(start, 1)] = std::nullopt;
  int depth = 1;
  while (!queue.empty()) {
    const std::optional<RouteBlock> current = queue.front();
    queue.pop_front();
    if (depth > max_depth) break;
    if (!current) {
      ++depth;
      queue.push_back(std::nullopt);
      if (!queue.front()) break;
      continue;
    }
    if (contains(targets, *current)) {
      std::vector<RouteBlock> path{*current};
      for (auto p = parent.at(key(*current, depth)); p; p = parent.at(key(*p, --depth))) path.push_back(*p);
      if (forward) std::reverse(path.begin(), path.end());
      return path;
    }
    for (RouteBlock next : neighbours(map, *current, forward)) {
      queue.push_back(next);
      parent[key(next, depth + 1)] = *current;
    }
  }
  return std::nullopt;
}

// §9 correction, fix 1: an off-route start joins the route.
std::vector<RouteBlock> join_start(const Map& map, std::vector<RouteBlock> route, const StartingBlocks& start) {
  if (contains(route, start.best)) return route;
  if (auto back = breadth_first(map, route.front(), start.candidates, kBackwardSearchDepth, false)) {
    route.insert(route.begin(), back->begin(), back->end() - 1);  // the path ends at route.front()
    return route;
  }
  const std::vector<RouteBlock> first_three(route.begin(), route.begin() + long(std::min<size_t>(3, route.size())));
  if (auto ahead = breadth_first(map, start.best, first_three, kForwardSearchDepth, true)) {
    auto joined = std::find(route.begin(), route.end(), ahead->back());
    route.erase(route.begin(), joined + 1);
    route.insert(route.begin(), ahead->begin(), ahead->end());
  }
  return route;
}

// §9 correction, fix 2: blocks in between two consecutive unlinked route blocks.
std::vector<RouteBlock> link_gaps(const Map& map, const std::vector<RouteBlock>& route) {
  std::vector<RouteBlock> linked;
  for (size_t i = 0; i < route.size(); ++i) {
    linked.push_back(route[i]);
    if (i + 1 == route.size() || contains(neighbours(map, route[i + 1], false), route[i])) continue;
    auto path = breadth_first(map, route[i], {route[i + 1]}, kForwardSearchDepth, true);
    if (path && path->size() >= 3) linked.insert(linked.end(), path->begin() + 1, path->end() - 1);
  }
  return linked;
}

// §9 correction, fix 3: the route ends before the first roadblock connector that overlaps an
// earlier one by more than 1 m² (the first connector is never tested).
std::vector<RouteBlock> cut_loops(const Map& map, std::vector<RouteBlock> route) {
  std::vector<Geometry> earlier;
  for (size_t i = 0; i < route.size(); ++i) {
    if (!route[i].is_connector) continue;
    const Ring& ring = block_polygon(map, route[i]);
    if (ring.size() < 3) continue;
    Geometry shape = Geometry::polygon(ring);
    const Bounds box = bounds_of(ring);
    for (const Geometry& other : earlier) {
      if (!box.intersects(other.bounds())) continue;
      if (shape.intersection(other).area() > kLoopOverlapArea) {
        route.resize(i);
        return route;
      }
    }
    earlier.push_back(std::move(shape));
  }
  return route;
}

}  // namespace

std::vector<RouteBlock> route_blocks(const Map& map, const std::vector<MapId>& roadblock_ids) {
  std::vector<RouteBlock> blocks;
  std::vector<MapId> seen;
  for (MapId id : roadblock_ids) {
    if (contains(seen, id)) continue;
    seen.push_back(id);
    if (map.roadblock(id)) blocks.push_back({id, false});
    else if (map.roadblock_connector(id)) blocks.push_back({id, true});
  }
  return blocks;
}

std::vector<LaneGraphNode> route_lanes(const Map& map, const std::vector<RouteBlock>& blocks) {
  std::vector<LaneGraphNode> lanes;
  for (const RouteBlock& b : blocks)
    for (LaneGraphNode lane : interior_lanes(map, b)) lanes.push_back(lane);
  return lanes;
}

std::vector<RouteBlock> corrected_route(const Map& map, std::vector<RouteBlock> blocks, const SE2& rear_axle) {
  if (blocks.empty()) return blocks;
  if (std::optional<StartingBlocks> start = starting_blocks(map, blocks, rear_axle))
    blocks = join_start(map, std::move(blocks), *start);
  return cut_loops(map, link_gaps(map, blocks));
}

LaneGraphNode starting_lane(const Map& map, const std::vector<LaneGraphNode>& lanes, const SE2& rear_axle) {
  std::optional<LaneGraphNode> best;
  double best_error = std::numeric_limits<double>::infinity();
  for (const LaneGraphNode& node : lanes) {
    if (!point_in_ring(polygon(map, node), rear_axle.position()) || baseline(map, node).empty()) continue;
    const NearestVertex v = nearest_vertex(baseline(map, node), rear_axle.position());
    const double error = std::abs(wrap_angle(v.heading - rear_axle.heading));
    if (error < best_error) best_error = error, best = node;
  }
  if (best) return *best;

  const OrientedBox box = ego_vehicle::footprint(rear_axle);
  const Geometry footprint = Geometry::from_box(box);
  double closest = std::numeric_limits<double>::infinity();
  LaneGraphNode chosen = lanes.front();
  for (const LaneGraphNode& node : lanes) {
    if (point_in_ring(polygon(map, node), box.center.position())) return node;
    if (polygon(map, node).size() < 3) continue;
    const double d = Geometry::polygon(polygon(map, node)).distance(footprint);
    if (d < closest) closest = d, chosen = node;
  }
  return chosen;
}

std::vector<LaneGraphNode> shortest_lane_path(const Map& map, const std::vector<LaneGraphNode>& candidates,
                                              LaneGraphNode start, RouteBlock target) {
  struct Entry {
    LaneGraphNode node;
    double dist;
    int depth;
  };
  std::vector<Entry> frontier{{start, 1.0, 1}}, expanded;
  std::map<std::pair<MapId, bool>, std::optional<LaneGraphNode>> parent;
  auto key = [](LaneGraphNode n) { return std::make_pair(n.id, n.is_connector); };
  parent[key(start)] = std::nullopt;
  std::optional<LaneGraphNode> end;
  while (!frontier.empty()) {
    size_t idx = 0;  // the smallest dist, the earliest queued on ties
    for (size_t i = 1; i < frontier.size(); ++i)
      if (frontier[i].dist < frontier[idx].dist) idx = i;
    const Entry current = frontier[idx];
    frontier.erase(frontier.begin() + long(idx));
    if (block_of(map, current.node) == target) {
      end = current.node;
      break;
    }
    expanded.push_back(current);
    for (LaneGraphNode next : outgoing(map, current.node)) {
      if (!contains(candidates, next)) continue;
      const double alt = current.dist + baseline(map, next).length();
      auto is_next = [&](const Entry& e) { return e.node == next; };
      auto queued = std::find_if(frontier.begin(), frontier.end(), is_next);
      if (queued != frontier.end()) {
        if (alt < queued->dist) {
          parent[key(next)] = current.node;
          *queued = {next, alt, current.depth + 1};
        }
      } else if (std::none_of(expanded.begin(), expanded.end(), is_next)) {
        parent[key(next)] = current.node;
        frontier.push_back({next, alt, current.depth + 1});
      }
    }
  }
  if (!end) {  // the cheapest of the deepest expanded lanes
    int max_depth = 0;
    for (const Entry& e : expanded) max_depth = std::max(max_depth, e.depth);
    const Entry* best = nullptr;
    for (const Entry& e : expanded)
      if (e.depth == max_depth && (!best || e.dist < best->dist)) best = &e;
    end = best->node;
  }
  std::vector<LaneGraphNode> path{*end};
  for (auto p = parent.at(key(*end)); p; p = parent.at(key(*p))) path.push_back(*p);
  std::reverse(path.begin(), path.end());
  return path;
}

PdmRoute pdm_route(const Map& map, const std::vector<MapId>& roadblock_ids, const SE2& rear_axle) {
  PdmRoute route;
  route.blocks = corrected_route(map, route_blocks(map, roadblock_ids), rear_axle);
  route.lanes = route_lanes(map, route.blocks);
  if (route.lanes.empty()) return route;
  route.start = starting_lane(map, route.lanes, rear_axle);
  const RouteBlock start_block = block_of(map, route.start);
  size_t start_idx = 0;  // numpy argmax over a boolean array: 0 when nothing matches
  for (size_t i = 0; i < route.blocks.size(); ++i)
    if (route.blocks[i] == start_block) {
      start_idx = i;
      break;
    }
  const size_t window_end = std::min(route.blocks.size(), start_idx + kCenterlineDepth);
  std::vector<SE2> states;
  for (LaneGraphNode node : shortest_lane_path(map, route.lanes, route.start, route.blocks[window_end - 1])) {
    const std::vector<SE2> lane_states = discrete_states(baseline(map, node));
    states.insert(states.end(), lane_states.begin(), lane_states.end());
  }
  route.centerline = DiscretePath(std::move(states));
  return route;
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
