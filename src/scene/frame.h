// Logs and frames as OpenScene records them (docs/reference/navsim.md §11.1): 2 Hz frames with the ego pose,
// dynamics, driving command, agent boxes in the frame's ego frame, traffic lights, the route and
// (optionally loaded) sensor data.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/image.h"
#include "geometry/se2.h"
#include "scene/map.h"

namespace sgdrive {

// NAVSIM's class names (docs/reference/navsim.md §8), in this order.
enum class AgentClass : uint8_t { vehicle, pedestrian, bicycle, traffic_cone, barrier, czone_sign, generic_object };
constexpr int kNumAgentClasses = 7;
const char* to_string(AgentClass c);
AgentClass agent_class_from_string(const std::string& name);  // throws Error on unknown names
// Vehicles, pedestrians and bicycles move and carry velocities; the rest are static objects.
inline bool is_dynamic(AgentClass c) { return c <= AgentClass::bicycle; }

// One `gt_boxes` row: centre, size and yaw, in the ego frame of the frame it belongs to.
struct Box3 {
  double x = 0, y = 0, z = 0, length = 0, width = 0, height = 0, heading = 0;
};

struct Annotation {
  AgentClass cls = AgentClass::vehicle;
  Box3 box;
  Vec2 velocity;             // ego frame (gt_velocity_3d components 0, 1)
  std::string track_token;   // persistent identity across frames
  std::string instance_token;
};

enum class TrafficLightState : uint8_t { green, yellow, red, unknown };
const char* to_string(TrafficLightState s);

struct TrafficLightStatus {
  MapId lane_connector_id = kNoId;
  TrafficLightState state = TrafficLightState::unknown;
  bool is_red() const { return state == TrafficLightState::red; }  // NAVSIM: non-red = green
};

// OpenScene's one-hot order: left, forward, right, unknown (docs/reference/navsim.md §1).
enum class DrivingCommand : uint8_t { left = 0, forward = 1, right = 2, unknown = 3 };
const char* to_string(DrivingCommand c);
inline std::array<float, 4> one_hot(DrivingCommand c) {
  std::array<float, 4> v{0, 0, 0, 0};
  v[static_cast<int>(c)] = 1;
  return v;
}
// The inverse: the largest entry's command (unknown when all are 0).
inline DrivingCommand command_from_one_hot(const std::array<float, 4>& v) {
  int best = 3;
  for (int i = 0; i < 4; ++i)
    if (v[size_t(i)] > v[size_t(best)]) best = i;
  return static_cast<DrivingCommand>(best);
}

struct EgoStatus {
  SE2 pose;             // rear axle, world frame
  Vec2 velocity;        // vehicle frame
  Vec2 acceleration;    // vehicle frame
};

// Pinhole camera; the extrinsic maps camera coordinates (OpenCV: x right, y down, z forward) into
// the ego (rear-axle) frame: p_ego = R * p_cam + t.
struct CameraCalibration {
  int width = 0, height = 0;
  std::array<double, 9> intrinsics{};           // row-major K
  std::array<double, 9> sensor2ego_rotation{};  // row-major R
  std::array<double, 3> sensor2ego_translation{};
  std::vector<double> distortion;               // empty for simworld
};

struct CameraImage {
  std::string name;  // cam_f0, cam_l0, ... (NAVSIM names, lower case)
  CameraCalibration calibration;
  Image image;
  // The JPEG as read from a file (an import): a writer stores these bytes as they are instead of
  // encoding `image` again, which may then stay empty.
  std::string jpeg;
};

// Points in the LiDAR frame, as NAVSIM's merged point cloud; lidar2ego places that frame.
struct LidarPointCloud {
  std::array<double, 9> lidar2ego_rotation{1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::array<double, 3> lidar2ego_translation{};
  std::vector<float> points;  // N x 4: x, y, z, intensity
  size_t size() const { return points.size() / 4; }
};

struct SensorData {
  std::vector<CameraImage> cameras;
  std::optional<LidarPointCloud> lidar;
  const CameraImage* camera(const std::string& name) const;
  bool empty() const { return cameras.empty() && !lidar; }
};

// Question-answer pairs about a frame (docs/reference/simworld.md §6); category: perception, prediction, planning.
struct QAPair {
  std::string category, question, answer;
};

struct Frame {
  std::string token;      // 16 hex characters
  int64_t timestamp_us = 0;
  EgoStatus ego;
  DrivingCommand command = DrivingCommand::unknown;
  std::vector<Annotation> annotations;
  std::vector<TrafficLightStatus> traffic_lights;
  std::vector<MapId> roadblock_ids;  // route: roadblock and roadblock-connector ids
  std::vector<QAPair> qa;
  SensorData sensors;                // filled only when a reader asks for sensors
};

struct Log {
  std::string name;
  std::string map_name;
  std::string vehicle_name;
  std::vector<Frame> frames;  // 2 Hz, in time order
};

}  // namespace sgdrive
