// Pedestrians (docs/reference/simworld.md §2): they walk along the walkways beside the roads, cross at crosswalks
// when the crossed road's approaches are red (or, where there is no light, when no vehicle is
// too close to stop), sometimes jaywalk, and never walk into a vehicle.
#pragma once

#include <deque>
#include <string>
#include <vector>

#include "common/config.h"
#include "common/rng.h"
#include "geometry/polyline.h"
#include "scene/map.h"
#include "simworld/traffic_bodies.h"
#include "simworld/traffic_driving.h"
#include "simworld/traffic_lights.h"

namespace sgdrive {

// A walking line along a road edge, inside a walkway.
struct Sidewalk {
  Polyline line;
  int road_side = 1;  // +1: the road lies to the left of the line's direction, -1: to the right
};

struct Crossing {
  MapId crosswalk = kNoId;
  Vec2 a, b;                   // ends, on the walkways either side
  std::vector<MapId> signals;  // connectors of the crossed road's approaches; all must be red
};

class PedestrianNetwork {
 public:
  explicit PedestrianNetwork(const Map& map);
  const std::vector<Sidewalk>& sidewalks() const { return sidewalks_; }
  const std::vector<Crossing>& crossings() const { return crossings_; }
  double total_length() const;

 private:
  std::vector<Sidewalk> sidewalks_;
  std::vector<Crossing> crossings_;
};

struct PedestrianConfig {
  double crossing_probability = 0.6;  // at a walkway end next to a crosswalk
  double jaywalk_rate_per_min = 0.05;  // per pedestrian on a walkway
};

void read_config(ConfigReader& reader, PedestrianConfig& config);

struct Pedestrian {
  std::string token;
  double length = 0.6, width = 0.6, height = 1.7, speed = 1.2;
  Vec2 position;
  double heading = 0;
  Vec2 velocity;

  struct Leg {
    Polyline line;
    int sidewalk = -1;          // walking along this sidewalk
    int direction = 1;          // along (+1) or against (-1) the sidewalk's line
    int crossing = -1;          // crossing this crosswalk
    bool jaywalk = false;
    bool needs_clearance = false;  // waits at its start until it is safe to go
  };
  std::deque<Leg> legs;
  double s = 0;                 // along legs.front()
  double waited = 0, blocked = 0;

  OrientedBox box() const { return {SE2(position, heading), length, width}; }
  // Crossing a road (at a crosswalk or not), or about to.
  bool on_road() const { return !legs.empty() && (legs.front().crossing >= 0 || legs.front().jaywalk); }
};

struct PedestrianWorld {
  const Map& map;
  const PedestrianNetwork& network;
  const TrafficLights& lights;
  const std::vector<Driver>& drivers;
  const std::vector<Body>& bodies;
  const BodyGrid& grid;
  double t = 0;
};

// A pedestrian walking along sidewalk `index` from arc length s.
Pedestrian make_pedestrian(const PedestrianNetwork& network, int index, double s, Rng& rng);
void step_pedestrian(Pedestrian& p, const PedestrianWorld& world, const PedestrianConfig& config, Rng& rng);

}  // namespace sgdrive
