// One log of the synthetic world (world.md §2-§4): traffic (IDM vehicles, parked vehicles, static
// objects, pedestrians, cyclists, traffic lights) and the ego expert, simulated at 10 Hz and
// recorded at 2 Hz as WorldSnapshots.
#pragma once

#include <vector>

#include "common/config.h"
#include "common/rng.h"
#include "scene/map.h"
#include "world/snapshot.h"

namespace sgdrive {

struct SimulationConfig {
  double duration_s = 60;  // recorded span; frames = duration_s * record_hz
  // Further fields (traffic density, expert style ranges, ...) are added by the simulation.
};

void read_config(ConfigReader& reader, SimulationConfig& config);

struct SimulatedLog {
  std::vector<WorldSnapshot> frames;  // 2 Hz, timestamps from 0
};

// Deterministic in (map, config, rng seed).
SimulatedLog simulate_log(const Map& map, const SimulationConfig& config, Rng rng);

}  // namespace sgdrive
