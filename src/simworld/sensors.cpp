// Sensor configuration (the NAVSIM camera rig, strict config reading) and the per-frame capture.
#include <cmath>

#include "common/error.h"
#include "simworld/sensors.h"

namespace sgdrive {
namespace {

struct Mount {
  const char* name;
  double x, y, z, yaw_deg;
};

// docs/reference/navsim.md §1 names the 8 cameras; their nuPlan mounting is not available here, so this rig is
// our choice: the front camera at (1.7, 0, 1.5) m, the side pairs at ±55°, ±110°, ±145° around
// the roof edge, the back camera looking straight back. With 63.7° each, neighbours overlap.
constexpr Mount kRig[] = {
    {"cam_f0", 1.7, 0.0, 1.5, 0},     {"cam_l0", 1.6, 0.5, 1.5, 55},    {"cam_l1", 1.0, 0.9, 1.5, 110},
    {"cam_l2", 0.0, 0.9, 1.5, 145},   {"cam_r0", 1.6, -0.5, 1.5, -55},  {"cam_r1", 1.0, -0.9, 1.5, -110},
    {"cam_r2", 0.0, -0.9, 1.5, -145}, {"cam_b0", -0.9, 0.0, 1.6, 180},
};

const Mount* find_mount(const std::string& name) {
  for (const Mount& m : kRig)
    if (name == m.name) return &m;
  return nullptr;
}

}  // namespace

const std::vector<std::string>& navsim_camera_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const Mount& m : kRig) out.push_back(m.name);
    return out;
  }();
  return names;
}

CameraConfig navsim_camera(const std::string& name, int width, int height) {
  const Mount* m = find_mount(name);
  require(m != nullptr, "unknown camera '{}' (expected one of {})", name, fmt::join(navsim_camera_names(), ", "));
  CameraConfig c;
  c.name = name, c.width = width, c.height = height;
  c.x = m->x, c.y = m->y, c.z = m->z, c.yaw_deg = m->yaw_deg;
  return c;
}

void read_config(ConfigReader& r, CameraConfig& c) {
  r.get("name", c.name);
  require(find_mount(c.name) != nullptr, "{}: field 'name' = '{}' is not a NAVSIM camera (expected one of {})",
          r.where(), c.name, fmt::join(navsim_camera_names(), ", "));
  r.get("width", c.width, 16, 8192);
  r.get("height", c.height, 16, 8192);
  r.get("hfov_deg", c.hfov_deg, 10.0, 170.0);
  r.get("x", c.x, -10.0, 10.0);
  r.get("y", c.y, -10.0, 10.0);
  r.get("z", c.z, 0.1, 5.0);
  r.get("yaw_deg", c.yaw_deg, -360.0, 360.0);
  r.get("pitch_deg", c.pitch_deg, -60.0, 60.0);
  r.get("max_distance_m", c.max_distance_m, 10.0, 1000.0);
  r.get("supersample", c.supersample, 1, 4);
  r.finish();
  // Colour and depth buffers take 16 bytes per rendered sample.
  require(int64_t(c.width) * c.height * c.supersample * c.supersample <= 40'000'000,
          "{}: width x height x supersample^2 = {} samples is too many (at most 40 million)", r.where(),
          int64_t(c.width) * c.height * c.supersample * c.supersample);
}

void read_config(ConfigReader& r, LidarConfig& c) {
  r.get("beams", c.beams, 1, 256);
  r.get("elevation_up_deg", c.elevation_up_deg, -89.0, 89.0);
  r.get("elevation_down_deg", c.elevation_down_deg, -89.0, 89.0);
  r.get("dense_beams", c.dense_beams, 0, 256);
  r.get("dense_up_deg", c.dense_up_deg, -89.0, 89.0);
  r.get("dense_down_deg", c.dense_down_deg, -89.0, 89.0);
  r.get("azimuth_steps", c.azimuth_steps, 8, 8192);
  r.get("max_range_m", c.max_range_m, 1.0, 500.0);
  r.get("min_range_m", c.min_range_m, 0.0, 50.0);
  r.get("x", c.x, -10.0, 10.0);
  r.get("y", c.y, -10.0, 10.0);
  r.get("z", c.z, 0.2, 5.0);
  r.get("range_noise_m", c.range_noise_m, 0.0, 1.0);
  r.get("dropout", c.dropout, 0.0, 1.0);
  r.finish();
  require(c.elevation_down_deg < c.elevation_up_deg || c.beams == 1,
          "{}: elevation_down_deg ({}) must be below elevation_up_deg ({})", r.where(), c.elevation_down_deg,
          c.elevation_up_deg);
  require(c.dense_beams <= c.beams, "{}: dense_beams ({}) exceeds beams ({})", r.where(), c.dense_beams, c.beams);
  if (c.dense_beams > 0 && c.dense_beams < c.beams)
    require(c.elevation_down_deg < c.dense_down_deg && c.dense_down_deg <= c.dense_up_deg &&
                c.dense_up_deg < c.elevation_up_deg,
            "{}: the dense band [{}, {}] must lie strictly inside [elevation_down_deg, elevation_up_deg]",
            r.where(), c.dense_down_deg, c.dense_up_deg);
  require(c.min_range_m < c.max_range_m, "{}: min_range_m must be below max_range_m", r.where());
}

void read_config(ConfigReader& r, SensorConfig& c) {
  if (r.has("cameras")) {
    nlohmann::json cameras;
    r.get("cameras", cameras);
    require(cameras.is_array(), "{}: field 'cameras' must be an array of objects", r.where());
    c.cameras.clear();
    for (size_t i = 0; i < cameras.size(); ++i) {
      ConfigReader cam_reader(cameras[i], fmt::format("{}: cameras[{}]", r.where(), i));
      CameraConfig cam;
      cam_reader.get("name", cam.name);
      if (find_mount(cam.name)) cam = navsim_camera(cam.name, cam.width, cam.height);
      read_config(cam_reader, cam);
      for (const CameraConfig& other : c.cameras)
        require(other.name != cam.name, "{}: camera '{}' appears twice", r.where(), cam.name);
      c.cameras.push_back(cam);
    }
  }
  if (r.has("lidar")) {
    nlohmann::json lidar;
    r.get("lidar", lidar);
    if (lidar.is_boolean()) {
      c.lidar = lidar.get<bool>();
    } else if (lidar.is_object()) {
      c.lidar = true;
      ConfigReader lidar_reader(lidar, r.where() + ": lidar");
      read_config(lidar_reader, c.lidar_config);
    } else {
      fail("{}: field 'lidar' must be true, false or an object of LiDAR settings", r.where());
    }
  }
  r.finish();
}

void check_snapshot(const WorldSnapshot& s) {
  const SE2& ego = s.ego.pose;
  require(std::isfinite(ego.x) && std::isfinite(ego.y) && std::isfinite(ego.heading),
          "snapshot at {} us: the ego pose is not finite", s.timestamp_us);
  for (const Actor& a : s.actors) {
    const OrientedBox& b = a.footprint;
    require(std::isfinite(b.center.x) && std::isfinite(b.center.y) && std::isfinite(b.center.heading) &&
                std::isfinite(b.length) && std::isfinite(b.width) && std::isfinite(a.height),
            "snapshot at {} us: actor '{}' has a non-finite box", s.timestamp_us, a.track_token);
  }
}

SensorData capture_sensors(const SensorWorld& world, const WorldSnapshot& snapshot, const SensorConfig& config,
                           const Photometry& photometry, uint64_t noise_seed) {
  SensorData data;
  for (size_t i = 0; i < config.cameras.size(); ++i) {
    const CameraConfig& cam = config.cameras[i];
    data.cameras.push_back({cam.name, camera_calibration(cam),
                            render_camera(world, snapshot, cam, photometry, derive_seed(noise_seed, i + 1)), {}});
  }
  if (config.lidar) data.lidar = cast_lidar(world, snapshot, config.lidar_config, derive_seed(noise_seed, 0));
  return data;
}

}  // namespace sgdrive
