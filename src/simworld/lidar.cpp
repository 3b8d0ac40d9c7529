// The LiDAR (docs/reference/simworld.md §5): a spinning multi-beam sensor ray-cast against the ground (z = 0, or the
// raised kerb / walkway top and its side), static solids (poles, signal heads, buildings, trees)
// and the actors' boxes. Points are returned in the LiDAR frame (x forward, y left, z up), whose
// axes are the ego's, as NAVSIM's merged cloud (docs/reference/navsim.md §11.1).
#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "simworld/sensors.h"

namespace sgdrive {
namespace {

constexpr double kDeg = M_PI / 180;

// Share of the emitted power a surface sends back (markings and signs are retro-reflective).
double reflectivity(Material m) {
  switch (m) {
    case Material::grass: return 0.15;
    case Material::road: return 0.08;
    case Material::carpark: return 0.10;
    case Material::walkway: return 0.25;
    case Material::kerb: return 0.30;
    case Material::marking_white: case Material::marking_yellow: return 0.70;
    case Material::building: return 0.30;
    case Material::roof: return 0.20;
    case Material::trunk: return 0.20;
    case Material::foliage: return 0.12;
    case Material::pole: return 0.45;
    case Material::signal_housing: return 0.20;
  }
  return 0.2;
}

double reflectivity(AgentClass c) {
  switch (c) {
    case AgentClass::vehicle: return 0.35;
    case AgentClass::pedestrian: return 0.20;
    case AgentClass::bicycle: return 0.30;
    case AgentClass::traffic_cone: return 0.60;
    case AgentClass::barrier: return 0.50;
    case AgentClass::czone_sign: return 0.80;
    case AgentClass::generic_object: return 0.30;
  }
  return 0.3;
}

// An upright box in the LiDAR frame.
struct Target {
  Vec2 center;
  double c, s;              // cos / sin of its heading
  double half_l, half_w;
  double z0, z1;            // relative to the sensor
  double reflectivity;
};

struct Hit {
  double t = 1e300;
  double reflectivity = 0;
  double cos_incidence = 1;
};

// Slab test; a ray starting inside the box sees nothing of it.
void intersect(const Target& b, double dx, double dy, double dz, Hit& hit) {
  // Ray in box coordinates: origin -R^T center, direction R^T d.
  double ox = -(b.c * b.center.x + b.s * b.center.y), oy = -(-b.s * b.center.x + b.c * b.center.y);
  double lx = b.c * dx + b.s * dy, ly = -b.s * dx + b.c * dy;
  double t_near = -1e300, t_far = 1e300, normal_cos = 1;
  auto slab = [&](double o, double d, double lo, double hi) {
    if (std::abs(d) < 1e-12) return o >= lo && o <= hi;
    double t0 = (lo - o) / d, t1 = (hi - o) / d;
    if (t0 > t1) std::swap(t0, t1);
    if (t0 > t_near) t_near = t0, normal_cos = std::abs(d);
    t_far = std::min(t_far, t1);
    return t_near <= t_far;
  };
  if (!slab(ox, lx, -b.half_l, b.half_l) || !slab(oy, ly, -b.half_w, b.half_w) || !slab(0, dz, b.z0, b.z1)) return;
  if (t_near <= 0 || t_near >= hit.t) return;
  hit = {t_near, b.reflectivity, normal_cos};
}

class Caster {
 public:
  Caster(const SensorWorld& world, const WorldSnapshot& snapshot, const LidarConfig& config)
      : world_(world), config_(config), elevations_(lidar_beam_elevations(config)) {
    pose_ = snapshot.ego.pose * SE2(config.x, config.y, 0);
    height_ = config.z;
    columns_.resize(config.azimuth_steps);
    for (const Actor& a : snapshot.actors)
      add_target(a.footprint, 0, a.height, reflectivity(a.cls));
    const double reach = config.max_range_m + world.max_solid_radius;
    int x0 = std::max(0, world.cell_x(pose_.x - reach)), x1 = std::min(world.nx - 1, world.cell_x(pose_.x + reach));
    int y0 = std::max(0, world.cell_y(pose_.y - reach)), y1 = std::min(world.ny - 1, world.cell_y(pose_.y + reach));
    for (int iy = y0; iy <= y1; ++iy)
      for (int ix = x0; ix <= x1; ++ix) {
        size_t cell = size_t(iy) * world.nx + ix;
        for (uint32_t k = world.solid_start[cell]; k < world.solid_start[cell + 1]; ++k) {
          const SensorWorld::Solid& s = world.solids[world.solid_items[k]];
          add_target(s.footprint, s.z0, s.z1, reflectivity(s.material));
        }
      }
  }

  LidarPointCloud cast(uint64_t noise_seed) {
    LidarPointCloud cloud;
    cloud.lidar2ego_translation = {config_.x, config_.y, config_.z};
    Rng rng(noise_seed);
    const int steps = config_.azimuth_steps;
    for (int j = 0; j < steps; ++j) {
      double azimuth = 2 * M_PI * j / steps, ca = std::cos(azimuth), sa = std::sin(azimuth);
      for (double elevation : elevations_) {
        double ce = std::cos(elevation);
        double dx = ce * ca, dy = ce * sa, dz = std::sin(elevation);
        Hit hit = ground(dx, dy, dz);
        for (uint32_t t : columns_[j]) intersect(targets_[t], dx, dy, dz, hit);
        if (hit.t > config_.max_range_m || hit.t < config_.min_range_m) continue;
        if (config_.dropout > 0 && rng.bernoulli(config_.dropout)) continue;
        double r = hit.t + (config_.range_noise_m > 0 ? rng.normal(0, config_.range_noise_m) : 0.0);
        double intensity = hit.reflectivity * (0.4 + 0.6 * hit.cos_incidence);
        for (double v : {dx * r, dy * r, dz * r, intensity}) cloud.points.push_back(static_cast<float>(v));
      }
    }
    return cloud;
  }

 private:
  // Registers a box in every azimuth column its footprint spans, as seen from the sensor.
  void add_target(const OrientedBox& box, double z0, double z1, double refl) {
    SE2 local = pose_.to_local(box.center);
    double radius = 0.5 * std::hypot(box.length, box.width);
    double dist = local.position().norm();
    if (dist - radius > config_.max_range_m) return;
    uint32_t id = static_cast<uint32_t>(targets_.size());
    targets_.push_back({local.position(), std::cos(local.heading), std::sin(local.heading), box.length / 2,
                        box.width / 2, z0 - height_, z1 - height_, refl});
    const int steps = config_.azimuth_steps;
    if (dist <= radius) {  // around the sensor: every column
      for (auto& c : columns_) c.push_back(id);
      return;
    }
    double mid = std::atan2(local.y, local.x), lo = 0, hi = 0;
    OrientedBox in_frame{local, box.length, box.width};
    for (Vec2 p : in_frame.corners()) {
      double d = wrap_angle(std::atan2(p.y, p.x) - mid);
      lo = std::min(lo, d), hi = std::max(hi, d);
    }
    const double step = 2 * M_PI / steps;
    int j0 = static_cast<int>(std::floor((mid + lo) / step)), j1 = static_cast<int>(std::ceil((mid + hi) / step));
    for (int j = j0; j <= j1 && j < j0 + steps; ++j) columns_[((j % steps) + steps) % steps].push_back(id);
  }

  SensorWorld::Surface surface(double t, double dx, double dy) const {
    return world_.surface_at(pose_.apply({t * dx, t * dy}));
  }

  // The ground: the raised top where the ray meets raised surface there, else the road / grass at
  // z = 0, else (raised ground under the ray's floor point but not at its top point) the side.
  Hit ground(double dx, double dy, double dz) const {
    Hit hit;
    if (dz >= 0) return hit;
    const double t_top = (height_ - SensorWorld::kRaisedHeight) / -dz, t_floor = height_ / -dz;
    if (t_top > config_.max_range_m) return hit;
    SensorWorld::Surface top = surface(t_top, dx, dy);
    if (top.raised) return {t_top, reflectivity(top.material), -dz};
    SensorWorld::Surface floor = surface(t_floor, dx, dy);
    if (!floor.raised) return {t_floor, reflectivity(floor.material), -dz};
    double lo = t_top, hi = t_floor;  // not raised at lo, raised at hi
    for (int k = 0; k < 10; ++k) {
      double mid = 0.5 * (lo + hi);
      (surface(mid, dx, dy).raised ? hi : lo) = mid;
    }
    return {hi, reflectivity(Material::kerb), std::sqrt(dx * dx + dy * dy)};
  }

  const SensorWorld& world_;
  const LidarConfig& config_;
  std::vector<double> elevations_;
  SE2 pose_;       // sensor position and heading, world frame
  double height_;  // sensor height above the ground
  std::vector<Target> targets_;
  std::vector<std::vector<uint32_t>> columns_;
};

}  // namespace

namespace {
// n values evenly spaced from `from` to `to`, both included (the midpoint when n == 1).
void spread(double from, double to, int n, std::vector<double>& out) {
  for (int i = 0; i < n; ++i) out.push_back(n == 1 ? 0.5 * (from + to) : from + (to - from) * i / (n - 1));
}
}  // namespace

std::vector<double> lidar_beam_elevations(const LidarConfig& c) {
  std::vector<double> deg;
  if (c.dense_beams == 0) {
    spread(c.elevation_up_deg, c.elevation_down_deg, c.beams, deg);
  } else {
    // The sparse beams split between the spans above and below the dense band by their extent,
    // each span's last beam one step short of the band.
    int sparse = c.beams - c.dense_beams;
    double above = c.elevation_up_deg - c.dense_up_deg, below = c.dense_down_deg - c.elevation_down_deg;
    int n_above = above + below > 0 ? static_cast<int>(std::lround(sparse * above / (above + below))) : 0;
    int n_below = sparse - n_above;
    if (n_above > 0) spread(c.elevation_up_deg, c.dense_up_deg + above / n_above, n_above, deg);
    spread(c.dense_up_deg, c.dense_down_deg, c.dense_beams, deg);
    if (n_below > 0) spread(c.dense_down_deg - below / n_below, c.elevation_down_deg, n_below, deg);
  }
  for (double& d : deg) d *= kDeg;
  return deg;
}

LidarPointCloud cast_lidar(const SensorWorld& world, const WorldSnapshot& snapshot, const LidarConfig& config,
                           uint64_t noise_seed) {
  check_snapshot(snapshot);
  return Caster(world, snapshot, config).cast(noise_seed);
}

}  // namespace sgdrive
