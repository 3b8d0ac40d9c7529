// NPC vehicles and cyclists (docs/reference/simworld.md §2): bodies and styles drawn per actor, spawned on lanes,
// driven by IDM along random lane routes with traffic lights, right of way, nudges around
// static objects and occasional lane changes.
#pragma once

#include <set>

#include "common/config.h"
#include "common/rng.h"
#include "simworld/traffic_driving.h"

namespace sgdrive {

struct NpcConfig {
  double speed_factor_min = 0.85, speed_factor_max = 1.1;  // desired speed / limit
  double lane_change_rate_per_min = 0.3;                    // per vehicle, when a neighbour lane exists
  double cyclist_speed_min = 4, cyclist_speed_max = 6;     // m/s (docs/reference/simworld.md §2)
};

void read_config(ConfigReader& reader, NpcConfig& config);

// Car, van or truck dimensions (metres): length, width, height.
struct VehicleBody {
  double length, width, height;
};
VehicleBody draw_vehicle_body(Rng& rng);

Driver make_npc_vehicle(const NpcConfig& config, Rng& rng);
Driver make_cyclist(const NpcConfig& config, Rng& rng);

// Puts the driver on `lane` at arc length `s` (reference point) with speed `v`, on a random
// route long enough for its look-ahead.
void place_driver(Driver& d, const LaneGraph& graph, MapId lane, double s, double v, Rng& rng);

// One step of decisions: acceleration from leader and right of way, nudges, lane changes.
// `claimed` holds the lanes someone started changing into this step (one per lane and step).
void npc_decide(Driver& d, const DriverView& view, const JunctionManager& junctions, const TrafficScene& scene,
                const NpcConfig& config, Rng& rng, std::set<MapId>& claimed);

// Moves along the path, keeps the route long enough and drops what lies behind.
void npc_advance(Driver& d, Rng& rng);

}  // namespace sgdrive
