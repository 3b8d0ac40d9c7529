// One log of the synthetic world (docs/reference/simworld.md §2-§4): traffic (IDM vehicles, parked vehicles, static
// objects, pedestrians, cyclists, traffic lights) and the ego expert, simulated at 10 Hz and
// recorded at 2 Hz as WorldSnapshots.
#pragma once

#include <functional>
#include <vector>

#include "common/config.h"
#include "common/rng.h"
#include "scene/map.h"
#include "simworld/expert.h"
#include "simworld/snapshot.h"
#include "simworld/traffic_lights.h"
#include "simworld/traffic_pedestrians.h"
#include "simworld/traffic_static.h"
#include "simworld/traffic_vehicles.h"

namespace sgdrive {

struct SimulationConfig {
  double duration_s = 60;  // recorded span; frames = duration_s * record_hz
  double warmup_s = 8;     // simulated before the first frame, so traffic is under way
  // Densities (docs/reference/simworld.md §2).
  double vehicles_per_km = 7;      // moving NPC vehicles per km of lane
  double cyclists_per_km = 1.0;    // per km of rightmost lane
  double pedestrians_per_km = 25;  // per km of walkway
  NpcConfig npc;                   // "npc": speed factors, lane-change rate, cyclist speeds
  StaticPlacement statics;         // "static": parked vehicles, car-park fill, objects
  PedestrianConfig pedestrians;    // "pedestrians": crossing probability, jaywalking rate
  TrafficLightConfig lights;       // "lights": phase timing
  ExpertConfig expert;             // "expert": ranges of the per-log driving style
};

void read_config(ConfigReader& reader, SimulationConfig& config);

struct SimulatedLog {
  std::vector<WorldSnapshot> frames;  // 2 Hz, timestamps from 0
};

// Deterministic in (map, config, rng seed).
SimulatedLog simulate_log(const Map& map, const SimulationConfig& config, Rng rng);

// The same, calling `observer` with the world at every 10 Hz step from the first recorded frame
// on (timestamps on the frames' clock; route ids filled, driving command left unknown). For
// checks that need more than the recorded frames, e.g. collision tests between frames.
using StepObserver = std::function<void(const WorldSnapshot&)>;
SimulatedLog simulate_log(const Map& map, const SimulationConfig& config, Rng rng, const StepObserver& observer);

}  // namespace sgdrive
