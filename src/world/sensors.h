// Sensors of the synthetic world (world.md §5): pinhole cameras rendered with a z-buffer
// rasterizer and a ray-cast spinning LiDAR, both from one static description of the town.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "common/config.h"
#include "common/rng.h"
#include "scene/frame.h"
#include "scene/map.h"
#include "world/snapshot.h"

namespace sgdrive {

struct CameraConfig {
  std::string name = "cam_f0";
  int width = 320, height = 180;
  // Mounting and field of view fields are added by the renderer.
};

struct LidarConfig {
  // Beam layout, range, mounting fields are added by the ray caster.
};

struct SensorConfig {
  std::vector<CameraConfig> cameras;  // default: cam_f0 only
  bool lidar = true;
  LidarConfig lidar_config;
};

void read_config(ConfigReader& reader, SensorConfig& config);

// Per-log appearance (world.md §5: time of day, noise).
struct Photometry {
  // Fields added by the renderer.
};
Photometry random_photometry(Rng& rng);

// Static geometry of a town, built once per map and shared (read-only) by all frames and threads.
class SensorWorld;
std::shared_ptr<const SensorWorld> build_sensor_world(const Map& map);

CameraCalibration camera_calibration(const CameraConfig& config);
Image render_camera(const SensorWorld& world, const WorldSnapshot& snapshot, const CameraConfig& config,
                    const Photometry& photometry, uint64_t noise_seed);
LidarPointCloud cast_lidar(const SensorWorld& world, const WorldSnapshot& snapshot, const LidarConfig& config,
                           uint64_t noise_seed);

// Both, as configured.
SensorData capture_sensors(const SensorWorld& world, const WorldSnapshot& snapshot, const SensorConfig& config,
                           const Photometry& photometry, uint64_t noise_seed);

}  // namespace sgdrive
