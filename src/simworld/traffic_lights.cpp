#include "simworld/traffic_lights.h"

#include <algorithm>
#include <cmath>
#include <map>

namespace sgdrive {

void read_config(ConfigReader& reader, TrafficLightConfig& c) {
  reader.get("green_min_s", c.green_min_s, 3.0, 120.0);
  reader.get("green_max_s", c.green_max_s, c.green_min_s, 120.0);
  reader.get("yellow_s", c.yellow_s, 2.0, 6.0);
  reader.get("all_red_min_s", c.all_red_min_s, 0.5, 10.0);
  reader.get("all_red_max_s", c.all_red_max_s, c.all_red_min_s, 10.0);
  reader.get("protected_phase_probability", c.protected_phase_probability, 0.0, 1.0);
  reader.finish();
}

namespace {

// Opposing approaches face each other within this angle (T and skewed junctions included).
constexpr double kOpposingTolerance = M_PI / 6;

struct Approach {
  MapId roadblock;
  double heading;  // direction of travel at the mouth
  std::vector<MapId> connectors;
};

}  // namespace

TrafficLights::TrafficLights(const Map& map, const TrafficLightConfig& config, Rng rng) {
  // Group signalised connectors by intersection, then by approach (the roadblock they leave).
  std::map<MapId, std::vector<Approach>> by_intersection;
  for (const auto& c : map.lane_connectors) {
    if (!c.has_traffic_light) continue;
    order_.push_back(c.id);
    const RoadblockConnector* rbc = map.roadblock_connector(c.roadblock_connector_id);
    MapId key = rbc && rbc->intersection_id != kNoId ? rbc->intersection_id : -c.roadblock_connector_id - 2;
    const Lane* exit = map.lane(c.exit_lane);
    auto& approaches = by_intersection[key];
    auto it = std::find_if(approaches.begin(), approaches.end(),
                           [&](const Approach& a) { return a.roadblock == exit->roadblock_id; });
    if (it == approaches.end()) {
      approaches.push_back({exit->roadblock_id, exit->baseline.heading_at(exit->baseline.length()), {}});
      it = approaches.end() - 1;
    }
    it->connectors.push_back(c.id);
  }
  for (auto& [key, approaches] : by_intersection) {
    bool protected_phases = rng.bernoulli(config.protected_phase_probability);
    std::vector<int> phase(approaches.size(), -1);
    int phases = 0;
    for (size_t i = 0; i < approaches.size(); ++i) {
      if (phase[i] >= 0) continue;
      phase[i] = phases;
      for (size_t j = i + 1; j < approaches.size() && !protected_phases; ++j)
        if (phase[j] < 0 && std::abs(wrap_angle(approaches[i].heading - approaches[j].heading - M_PI)) < kOpposingTolerance)
          phase[j] = phases;
      ++phases;
    }
    Intersection x;
    for (int p = 0; p < phases; ++p) x.green.push_back(rng.uniform(config.green_min_s, config.green_max_s));
    x.yellow = config.yellow_s;
    x.all_red = rng.uniform(config.all_red_min_s, config.all_red_max_s);
    for (double g : x.green) x.cycle += g + x.yellow + x.all_red;
    x.offset = rng.uniform(0, x.cycle);
    for (size_t i = 0; i < approaches.size(); ++i)
      for (MapId c : approaches[i].connectors) phase_of_[c] = {int(intersections_.size()), phase[i]};
    intersections_.push_back(x);
  }
}

double TrafficLights::phase_start(const Intersection& x, int phase) const {
  double t = 0;
  for (int p = 0; p < phase; ++p) t += x.green[size_t(p)] + x.yellow + x.all_red;
  return t;
}

TrafficLightState TrafficLights::state(MapId connector, double t) const {
  auto it = phase_of_.find(connector);
  if (it == phase_of_.end()) return TrafficLightState::unknown;
  const Intersection& x = intersections_[size_t(it->second.intersection)];
  double into = std::fmod(t + x.offset, x.cycle) - phase_start(x, it->second.phase);
  if (into < 0) into += x.cycle;
  double green = x.green[size_t(it->second.phase)];
  if (into < green) return TrafficLightState::green;
  if (into < green + x.yellow) return TrafficLightState::yellow;
  return TrafficLightState::red;
}

double TrafficLights::time_until_green(MapId connector, double t) const {
  auto it = phase_of_.find(connector);
  if (it == phase_of_.end()) return 0.0;
  const Intersection& x = intersections_[size_t(it->second.intersection)];
  double into = std::fmod(t + x.offset, x.cycle) - phase_start(x, it->second.phase);
  if (into < 0) into += x.cycle;
  return into < x.green[size_t(it->second.phase)] ? 0.0 : x.cycle - into;
}

bool TrafficLights::same_phase(MapId a, MapId b) const {
  auto ia = phase_of_.find(a), ib = phase_of_.find(b);
  return ia != phase_of_.end() && ib != phase_of_.end() && ia->second.intersection == ib->second.intersection &&
         ia->second.phase == ib->second.phase;
}

std::vector<TrafficLightStatus> TrafficLights::statuses(double t) const {
  std::vector<TrafficLightStatus> out;
  out.reserve(order_.size());
  for (MapId c : order_) out.push_back({c, state(c, t)});
  return out;
}

}  // namespace sgdrive
