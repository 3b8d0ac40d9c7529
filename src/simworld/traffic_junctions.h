// Right of way inside intersections (docs/reference/simworld.md §2): which lane connectors conflict, who yields to
// whom, and a per-step reservation scheme that lets a driver enter a connector only when its
// light allows it, it has stopped at a stop sign, no conflicting connector is occupied or
// granted, no higher-priority driver is about to arrive, and its exit is clear.
#pragma once

#include <map>
#include <set>
#include <unordered_map>
#include <vector>

#include "scene/map.h"
#include "simworld/traffic_lights.h"

namespace sgdrive {

enum class JunctionControl : uint8_t { none, light, stop_sign, yield_sign };

struct ConnectorRule {
  JunctionControl control = JunctionControl::none;
  // Where drivers stop, relative to the connector's start along its exit lane (<= 0: before it;
  // the near edge of the stop line when there is one).
  double stop_offset = 0;
  std::vector<MapId> conflicts;  // connectors of the same intersection whose paths meet this one
  std::vector<MapId> yields_to;  // the conflicts with priority over this one
};

class JunctionRules {
 public:
  JunctionRules(const Map& map, const TrafficLights& lights);
  const ConnectorRule& rule(MapId connector) const { return rules_.at(connector); }

 private:
  std::unordered_map<MapId, ConnectorRule> rules_;
};

// What a driver approaching a connector reports each step.
struct JunctionRequest {
  int driver = -1;
  MapId connector = kNoId;
  double distance = 0;      // front bumper to the stop point, m
  double speed = 0;
  bool can_stop = true;      // comfortably before the stop point
  bool can_stop_hard = true; // with maximum braking
  double stopped_time = 0;  // seconds spent standing at the stop point
  bool exit_clear = true;   // room beyond the connector for the whole vehicle
};

struct JunctionTiming {
  // Decisions are taken (and bind: a granted driver reserves its connector) once a driver is
  // this close in time or distance; farther drivers keep approaching undecided. A yielding
  // driver also needs this much time before the next priority driver arrives.
  double decision_horizon_s = 4.5;
  double decision_distance = 15.0;
  double stop_sign_wait_s = 0.8;
};

class JunctionManager {
 public:
  JunctionManager(const JunctionRules& rules, const TrafficLights& lights, JunctionTiming timing = {})
      : rules_(rules), lights_(lights), timing_(timing) {}

  // `occupied`: (driver, connector) for every connector a driver's body is on or past the stop
  // point of; those reserve their connector unconditionally.
  void update(double t, const std::vector<std::pair<int, MapId>>& occupied, const std::vector<JunctionRequest>& requests);
  // Refused this step: the driver must stop at the stop point. Drivers not yet within the
  // decision horizon are neither granted nor refused.
  bool refused(int driver, MapId connector) const { return refusals_.count({driver, connector}) > 0; }

 private:
  bool light_allows(const JunctionRequest& r, double t) const;
  bool within_horizon(const JunctionRequest& r) const;

  const JunctionRules& rules_;
  const TrafficLights& lights_;
  JunctionTiming timing_;
  std::set<std::pair<int, MapId>> grants_, refusals_;
  std::map<std::pair<int, MapId>, double> first_request_;  // first-come first-served order
};

}  // namespace sgdrive
