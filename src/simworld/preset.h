// A world preset (configs/world/<name>.json): how many towns and logs per split, and the
// configuration of every part of the synthetic world.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/config.h"
#include "simworld/filter.h"
#include "simworld/sensors.h"
#include "simworld/simulation.h"
#include "simworld/town.h"

namespace sgdrive {

struct SplitConfig {
  std::string name;
  int towns = 1;
  int logs_per_town = 1;
};

struct WorldPreset {
  std::string name;
  uint64_t seed = 0;
  std::vector<SplitConfig> splits;  // train and test use different towns (different seeds)
  TownConfig town;
  SimulationConfig simulation;
  SensorConfig sensors;
  SceneFilterConfig filter;
  double annotation_range_m = 80;   // agents farther from the ego are not annotated
  int jpeg_quality = 90;
};

// `name_or_path`: a preset shipped with sgdrive (tiny, navtest, ...; compiled into the binary) or
// a path to a JSON file.
WorldPreset load_world_preset(const std::string& name_or_path);
WorldPreset parse_world_preset(const nlohmann::json& json, const std::string& where);
std::vector<std::string> builtin_world_presets();

}  // namespace sgdrive
