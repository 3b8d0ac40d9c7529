#include "scene/frame.h"

#include "common/error.h"

namespace sgdrive {

namespace {
const char* const kClassNames[kNumAgentClasses] = {"vehicle", "pedestrian", "bicycle", "traffic_cone",
                                                   "barrier", "czone_sign", "generic_object"};
}

const char* to_string(AgentClass c) { return kClassNames[static_cast<int>(c)]; }

AgentClass agent_class_from_string(const std::string& name) {
  for (int i = 0; i < kNumAgentClasses; ++i)
    if (name == kClassNames[i]) return static_cast<AgentClass>(i);
  fail("unknown agent class '{}'", name);
}

const char* to_string(TrafficLightState s) {
  switch (s) {
    case TrafficLightState::green: return "green";
    case TrafficLightState::yellow: return "yellow";
    case TrafficLightState::red: return "red";
    default: return "unknown";
  }
}

const char* to_string(DrivingCommand c) {
  switch (c) {
    case DrivingCommand::left: return "left";
    case DrivingCommand::forward: return "forward";
    case DrivingCommand::right: return "right";
    default: return "unknown";
  }
}

const CameraImage* SensorData::camera(const std::string& name) const {
  for (const auto& c : cameras)
    if (c.name == name) return &c;
  return nullptr;
}

}  // namespace sgdrive
