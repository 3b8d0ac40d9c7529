// The state of a simulated world at one recorded instant: what the traffic simulation produces
// and what the sensors (camera, LiDAR) and the log recorder consume. World frame throughout.
#pragma once

#include <string>
#include <vector>

#include "geometry/box.h"
#include "scene/frame.h"

namespace sgdrive {

struct Actor {
  std::string track_token;   // stable over the log
  AgentClass cls = AgentClass::vehicle;
  OrientedBox footprint;     // world frame, heading = direction the box faces
  double height = 1.5;       // boxes stand on the ground (z = 0 at the bottom)
  Vec2 velocity;             // world frame, m/s (zero for static objects)
};

struct WorldSnapshot {
  int64_t timestamp_us = 0;
  EgoStatus ego;                                  // rear axle pose (world), vehicle-frame dynamics
  std::vector<Actor> actors;                      // everything except the ego
  std::vector<TrafficLightStatus> traffic_lights; // every signalised lane connector of the map
  std::vector<MapId> route_roadblock_ids;         // the ego's route (roadblocks and connectors)
  DrivingCommand command = DrivingCommand::unknown;
};

}  // namespace sgdrive
