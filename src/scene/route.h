// The route centerline and the driving command (navsim.md §1, §9): shared by the synthetic world
// (which logs the command) and the scorer (EP projects onto the centerline). Torch-free.
#pragma once

#include <vector>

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

// The route's blocks (roadblock or roadblock-connector ids) with duplicates removed, keeping the
// first occurrence; ids found in neither layer are dropped (navsim.md §9 "Route").
struct RouteBlock {
  MapId id = kNoId;
  bool is_connector = false;
};
std::vector<RouteBlock> route_blocks(const Map& map, const std::vector<MapId>& roadblock_ids);

// The interior lanes / lane connectors of the route blocks, in route order.
std::vector<LaneGraphNode> route_lanes(const Map& map, const std::vector<RouteBlock>& blocks);

// PDM-Closed's centerline (navsim.md §9): the starting lane, then Dijkstra over route lanes to a
// lane of the block 29 places further, baselines concatenated. Empty when the route has no lanes.
Polyline route_centerline(const Map& map, const std::vector<MapId>& roadblock_ids, const SE2& rear_axle);

// OpenScene's driving command (navsim.md §1): the centerline pose 20 m beyond the ego's
// projection, in the frame of the centerline pose at the projection; |y| >= 2 m turns.
DrivingCommand driving_command(const Polyline& centerline, const SE2& rear_axle);

}  // namespace sgdrive
