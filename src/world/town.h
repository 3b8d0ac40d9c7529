// Procedural towns (world.md §1): a road network of straight and curved roads, 4-way and T
// intersections, 1-3 lanes per direction, one-way streets, with every nuPlan layer filled.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "common/config.h"
#include "scene/map.h"

namespace sgdrive {

struct TownConfig {
  // Fields are added by the town generator; each is read by read_config below.
};

void read_config(ConfigReader& reader, TownConfig& config);

// Same config + seed -> identical map. The map is finalized.
std::shared_ptr<Map> generate_town(const TownConfig& config, uint64_t seed, const std::string& name);

}  // namespace sgdrive
