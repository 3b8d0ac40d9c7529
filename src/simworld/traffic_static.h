// Things that never move (docs/reference/simworld.md §2): parked vehicles at the kerb (where the kerb has room)
// and in car parks, and traffic cones, barriers and other objects at lane edges, some of them
// reaching into the lane so that drivers have to nudge past.
#pragma once

#include <vector>

#include "common/config.h"
#include "common/rng.h"
#include "geometry/box.h"
#include "scene/frame.h"
#include "simworld/traffic_path.h"

namespace sgdrive {

struct StaticActor {
  AgentClass cls = AgentClass::vehicle;
  OrientedBox box;
  double height = 1.5;
};

struct StaticPlacement {
  double parked_per_km = 4;          // kerbside, per km of rightmost lane, where there is room
  double carpark_fill = 0.5;         // fraction of each car park's area filled
  double objects_per_km = 1.0;       // cones / barriers / objects per km of rightmost lane
  double max_intrusion = 0.8;        // how far an object reaches into its lane, m
};

void read_config(ConfigReader& reader, StaticPlacement& config);

// Parked vehicles first, then objects; nothing overlaps anything placed before it.
std::vector<StaticActor> place_static_actors(const LaneGraph& graph, const StaticPlacement& config, Rng& rng);

}  // namespace sgdrive
