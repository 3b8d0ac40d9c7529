// The route as PDM-Closed reads it (docs/reference/navsim.md §9) and the driving command (§1):
// shared by the synthetic world (which logs the command) and the scorer (EP projects onto the
// centerline, PDM-Closed drives along it). Torch-free.
#pragma once

#include <vector>

#include "geometry/discrete_path.h"
#include "geometry/polyline.h"
#include "geometry/se2.h"
#include "scene/frame.h"
#include "scene/map.h"

namespace sgdrive {

// A lane or a lane connector: the nodes of the lane graph. Lane and connector ids live in
// different layers, so a node is identified by both.
struct LaneGraphNode {
  MapId id = kNoId;
  bool is_connector = false;
  bool operator==(const LaneGraphNode& o) const { return id == o.id && is_connector == o.is_connector; }
};

// A roadblock or a roadblock connector: the nodes of the roadblock graph.
struct RouteBlock {
  MapId id = kNoId;
  bool is_connector = false;
  bool operator==(const RouteBlock& o) const { return id == o.id && is_connector == o.is_connector; }
};

// The route's blocks with duplicates removed, keeping the first occurrence; each id is looked up
// as a roadblock, else as a roadblock connector; ids found in neither layer are dropped (§9 "Route").
std::vector<RouteBlock> route_blocks(const Map& map, const std::vector<MapId>& roadblock_ids);

// The interior lanes / lane connectors of the route blocks, in route order.
std::vector<LaneGraphNode> route_lanes(const Map& map, const std::vector<RouteBlock>& blocks);

// PDM-Closed's route correction (§9 "Route correction"): an off-route start is joined to the route
// (backward search from the route's first block, else forward search into one of its first three),
// missing links between consecutive blocks are filled in, and the route is cut where a roadblock
// connector overlaps an earlier one by more than 1 m².
std::vector<RouteBlock> corrected_route(const Map& map, std::vector<RouteBlock> blocks, const SE2& rear_axle);

// What PDM-Closed makes of a scene's route at its first step (§9): the corrected route, its lanes,
// the starting lane and the centerline from it (Dijkstra to a lane of the block 29 places further,
// the lanes' discrete baselines concatenated). Without route lanes, `lanes` is empty, `start` is
// kNoId and the centerline is empty.
struct PdmRoute {
  std::vector<RouteBlock> blocks;
  std::vector<LaneGraphNode> lanes;
  LaneGraphNode start;
  DiscretePath centerline;
};
PdmRoute pdm_route(const Map& map, const std::vector<MapId>& roadblock_ids, const SE2& rear_axle);

// The starting lane among `lanes` (§9 "Starting lane"): of those whose polygon holds the rear
// axle, the smallest heading error at the baseline vertex nearest to it; else the first holding
// the box centre; else the one closest to the ego footprint. `lanes` must not be empty.
LaneGraphNode starting_lane(const Map& map, const std::vector<LaneGraphNode>& lanes, const SE2& rear_axle);

// The shortest lane sequence from `start` to a lane of block `target` over `candidates`, by
// NAVSIM's Dijkstra (§9: dist and depth start at 1, ties to the earliest queued, a queued lane is
// re-parented only by a strictly cheaper path); unreachable: the cheapest of the deepest expanded.
std::vector<LaneGraphNode> shortest_lane_path(const Map& map, const std::vector<LaneGraphNode>& candidates,
                                              LaneGraphNode start, RouteBlock target);

// OpenScene's driving command (§1): the centerline pose 20 m beyond the ego's projection, in the
// frame of the centerline pose at the projection; |y| >= 2 m turns.
DrivingCommand driving_command(const Polyline& centerline, const SE2& rear_axle);

}  // namespace sgdrive
