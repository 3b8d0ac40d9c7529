// Sensors of the synthetic world (docs/reference/simworld.md §5): pinhole cameras rendered with a z-buffer
// rasterizer and a ray-cast spinning LiDAR, both from one static description of the town.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "common/config.h"
#include "common/rng.h"
#include "geometry/box.h"
#include "scene/frame.h"
#include "scene/map.h"
#include "simworld/snapshot.h"

namespace sgdrive {

// A pinhole camera mounted on the ego. Mounting is relative to the rear axle (ego frame: x
// forward, y left, z up). NAVSIM's cam_f0 has fx ≈ 1545 px at 1920 px width (docs/reference/navsim.md §11.1),
// i.e. a horizontal field of view of 2·atan(960/1545) ≈ 63.7°.
struct CameraConfig {
  std::string name = "cam_f0";
  int width = 320, height = 180;
  double hfov_deg = 63.7;
  double x = 1.7, y = 0.0, z = 1.5;  // metres, ego frame
  double yaw_deg = 0;                // counter-clockwise from the ego's x axis
  double pitch_deg = 0;              // positive tilts the optical axis down
  double max_distance_m = 120;       // geometry farther away is left to the horizon band
  int supersample = 2;               // render at k× resolution and box-filter (anti-aliasing)
};

// NAVSIM's 8 cameras (docs/reference/navsim.md §1): cam_f0, cam_l0, cam_l1, cam_l2, cam_r0, cam_r1, cam_r2,
// cam_b0, with this project's choice of mounting (yaws 0, ±55°, ±110°, ±145°, 180°; the exact
// nuPlan rig is not public here). Throws Error for any other name.
CameraConfig navsim_camera(const std::string& name, int width = 320, int height = 180);
const std::vector<std::string>& navsim_camera_names();

// A spinning multi-beam LiDAR. Beams: `beams` in total; `dense_beams` of them spaced evenly in
// [dense_down_deg, dense_up_deg] (where objects 10–50 m away are, as in Pandar-type sensors), the
// rest spread evenly over the remainder of [elevation_down_deg, elevation_up_deg].
struct LidarConfig {
  int beams = 32;
  double elevation_up_deg = 10, elevation_down_deg = -30;
  int dense_beams = 20;
  double dense_up_deg = 2, dense_down_deg = -4;
  int azimuth_steps = 450;            // columns per revolution (0.8°), starting straight ahead
  double max_range_m = 80, min_range_m = 1.0;
  double x = 1.5, y = 0.0, z = 1.9;   // mounting, ego frame (metres)
  double range_noise_m = 0.02;        // Gaussian, along the ray
  double dropout = 0.01;              // probability that a return is lost
};

// Beam elevations (radians), from the top beam down.
std::vector<double> lidar_beam_elevations(const LidarConfig& config);

struct SensorConfig {
  std::vector<CameraConfig> cameras{CameraConfig{}};  // default: cam_f0 only
  bool lidar = true;
  LidarConfig lidar_config;
};

// {"cameras": [{"name": "cam_f0", "width": 320, ...}, ...], "lidar": true | false | {LiDAR fields}}.
// A camera object starts from navsim_camera(name) and overrides the fields it names.
void read_config(ConfigReader& reader, CameraConfig& config);
void read_config(ConfigReader& reader, LidarConfig& config);
void read_config(ConfigReader& reader, SensorConfig& config);

// Per-log appearance (docs/reference/simworld.md §5: time of day, noise). Colours are display values in [0, 1].
struct Photometry {
  double exposure = 1.0;                    // overall gain
  std::array<double, 3> tint{1, 1, 1};      // per-channel gain (warm at low sun)
  double sun_elevation_deg = 45, sun_azimuth_deg = 30;  // world frame, azimuth from +x, CCW
  double visibility_m = 600;                // haze: half of the colour is haze at this depth
  double noise_std = 0.01;                  // per-pixel, per-channel, fraction of full scale
};
// A random time of day (sun 8°–70° high, any azimuth; warmer and darker when low), exposure
// 0.8–1.15, haze (visibility 300–1500 m) and noise (0.4–2 % of full scale).
Photometry random_photometry(Rng& rng);

// What a surface is made of: its colour for the camera, reflectivity for the LiDAR.
enum class Material : uint8_t {
  grass, road, carpark, walkway, kerb, marking_white, marking_yellow,
  building, roof, trunk, foliage, pole, signal_housing,
};

// Static geometry of a town, built once per map and shared (read-only) by all frames and threads.
// World coordinates in double; a uniform grid of square cells keeps each frame to the geometry
// within sensor range.
class SensorWorld {
 public:
  struct Vec3 {
    double x = 0, y = 0, z = 0;
  };
  struct Triangle {
    std::array<Vec3, 3> v;
    Material material = Material::road;
  };
  // An upright box standing from z0 to z1 (poles, signal housings, buildings, tree crowns).
  struct Solid {
    OrientedBox footprint;
    double z0 = 0, z1 = 0;
    Material material = Material::pole;
  };
  // A traffic-light head over the approach lane of one signalised lane connector; its lamps
  // face `facing` (pointing back at the approaching traffic) and show that connector's state.
  struct SignalHead {
    MapId lane_connector_id = kNoId;
    Vec3 center;
    double facing = 0;
  };
  // US signal heads: 12-inch (0.3 m) lenses, red over yellow over green, in a dark housing.
  static constexpr double kLampSize = 0.3, kLampSpacing = 0.36;
  static constexpr double kHousingWidth = 0.42, kHousingHeight = 1.15, kHousingDepth = 0.3;
  // What the LiDAR sees at a ground position.
  struct Surface {
    Material material = Material::grass;
    bool raised = false;  // kerb / walkway top at kRaisedHeight
  };
  static constexpr double kRaisedHeight = 0.15;  // kerbs and walkways (the brief's ~0.15 m)

  double cell_size = 10;
  Vec2 origin;        // world position of cell (0, 0)'s lower-left corner
  int nx = 0, ny = 0;

  std::vector<Triangle> triangles;  // static surfaces and walls, each in exactly one cell
  std::vector<Solid> solids;        // each listed in the cell holding its centre
  std::vector<SignalHead> signal_heads;
  double max_solid_radius = 0;      // half-diagonal of the largest solid footprint (culling margin)

  // Per cell (index iy * nx + ix), compressed: items of cell c are [start[c], start[c + 1]).
  std::vector<uint32_t> triangle_start, triangle_items;
  std::vector<uint32_t> solid_start, solid_items;
  std::vector<uint32_t> surface_start, surface_items;  // flat triangles, most visible first

  int cell_x(double wx) const;  // may lie outside [0, nx)
  int cell_y(double wy) const;
  bool cell_valid(int ix, int iy) const { return ix >= 0 && iy >= 0 && ix < nx && iy < ny; }
  // The top surface at a world position (grass where the town has nothing).
  Surface surface_at(Vec2 p) const;
};

struct SensorWorldOptions {
  bool scenery = true;  // street lamps, and buildings and trees on the land away from the roads
};
std::shared_ptr<const SensorWorld> build_sensor_world(const Map& map, const SensorWorldOptions& options = {});

CameraCalibration camera_calibration(const CameraConfig& config);
// The renderer and the ray caster start with this: a non-finite ego pose or actor box throws Error
// naming the timestamp and the actor.
void check_snapshot(const WorldSnapshot& snapshot);
// Pixel (i, j) samples image point u = i, v = j of camera_calibration(config)'s projection.
Image render_camera(const SensorWorld& world, const WorldSnapshot& snapshot, const CameraConfig& config,
                    const Photometry& photometry, uint64_t noise_seed);
// Returns only hits within [min_range_m, max_range_m]; intensity is a reflectance in [0, 1].
LidarPointCloud cast_lidar(const SensorWorld& world, const WorldSnapshot& snapshot, const LidarConfig& config,
                           uint64_t noise_seed);

// Both, as configured; each sensor draws its noise from its own stream of noise_seed.
SensorData capture_sensors(const SensorWorld& world, const WorldSnapshot& snapshot, const SensorConfig& config,
                           const Photometry& photometry, uint64_t noise_seed);

}  // namespace sgdrive
