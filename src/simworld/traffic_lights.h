// Fixed-time traffic lights (docs/reference/simworld.md §2): per signalised intersection a cycle of phases over its
// approaches, each phase green, then yellow, then all-red, with a random offset per intersection.
#pragma once

#include <unordered_map>
#include <vector>

#include "common/config.h"
#include "common/rng.h"
#include "scene/frame.h"
#include "scene/map.h"

namespace sgdrive {

struct TrafficLightConfig {
  double green_min_s = 8, green_max_s = 16;   // per phase, drawn per intersection
  double yellow_s = 3;
  double all_red_min_s = 1, all_red_max_s = 2;
  // Intersections giving every approach its own phase (protected turns); the others let
  // opposing approaches share a phase, so their left turns yield to oncoming traffic.
  double protected_phase_probability = 0.15;
};

void read_config(ConfigReader& reader, TrafficLightConfig& config);

class TrafficLights {
 public:
  TrafficLights(const Map& map, const TrafficLightConfig& config, Rng rng);

  // unknown for connectors without a light.
  TrafficLightState state(MapId connector, double t) const;
  // Seconds until the connector next turns green (0 when green now).
  double time_until_green(MapId connector, double t) const;
  // Two signalised connectors are green at the same time.
  bool same_phase(MapId a, MapId b) const;
  // Every signalised connector in map order.
  std::vector<TrafficLightStatus> statuses(double t) const;

 private:
  struct Intersection {
    std::vector<double> green;  // per phase
    double yellow = 3, all_red = 1, cycle = 0, offset = 0;
  };
  struct Phase {
    int intersection = 0, phase = 0;
  };
  double phase_start(const Intersection& x, int phase) const;

  std::vector<Intersection> intersections_;
  std::unordered_map<MapId, Phase> phase_of_;
  std::vector<MapId> order_;
};

}  // namespace sgdrive
