#include "features/occupancy_target.h"

#include <cmath>

#include "common/error.h"
#include "geometry/polygon.h"

namespace sgdrive {
namespace {

int cells_along(double lo, double hi, double size) { return static_cast<int>(std::lround((hi - lo) / size)); }

void require_whole_cells(const ConfigReader& reader, const char* axis, double lo, double hi, double size) {
  double n = (hi - lo) / size;
  require(hi > lo, "{}: {}_max = {} must exceed {}_min = {}", reader.where(), axis, hi, axis, lo);
  require(std::abs(n - std::round(n)) < 1e-6,
          "{}: the {} range [{}, {}) is not a whole number of {} m voxels", reader.where(), axis, lo, hi, size);
}

// The snapped polygon vertex of a point in metres: OpenCV's int() of the cell coordinate, which
// truncates toward zero.
struct Cell {
  long ix, iy;
};
Cell snap(const OccupancyGridConfig& c, double x, double y) {
  return {static_cast<long>((x - c.x_min) / c.voxel_size), static_cast<long>((y - c.y_min) / c.voxel_size)};
}

bool on_segment(Cell p, Cell a, Cell b) {
  long cross = (b.ix - a.ix) * (p.iy - a.iy) - (b.iy - a.iy) * (p.ix - a.ix);
  return cross == 0 && p.ix >= std::min(a.ix, b.ix) && p.ix <= std::max(a.ix, b.ix) &&
         p.iy >= std::min(a.iy, b.iy) && p.iy <= std::max(a.iy, b.iy);
}

}  // namespace

int OccupancyGridConfig::nx() const { return cells_along(x_min, x_max, voxel_size); }
int OccupancyGridConfig::ny() const { return cells_along(y_min, y_max, voxel_size); }
int OccupancyGridConfig::nz() const { return cells_along(z_min, z_max, voxel_size); }

void read_config(ConfigReader& reader, OccupancyGridConfig& config) {
  reader.get("x_min", config.x_min, -200.0, 200.0);
  reader.get("x_max", config.x_max, -200.0, 200.0);
  reader.get("y_min", config.y_min, -200.0, 200.0);
  reader.get("y_max", config.y_max, -200.0, 200.0);
  reader.get("z_min", config.z_min, -50.0, 50.0);
  reader.get("z_max", config.z_max, -50.0, 50.0);
  reader.get("voxel_size", config.voxel_size, 0.01, 10.0);
  reader.get("corridor_half_width_m", config.corridor_half_width_m, 0.0, 200.0);
  reader.get("corridor_mask", config.corridor_mask);
  reader.finish();
  require_whole_cells(reader, "x", config.x_min, config.x_max, config.voxel_size);
  require_whole_cells(reader, "y", config.y_min, config.y_max, config.voxel_size);
  require_whole_cells(reader, "z", config.z_min, config.z_max, config.voxel_size);
}

size_t OccupancyGrid::occupied() const {
  size_t n = 0;
  for (uint8_t c : cells) n += c;
  return n;
}

OccupancyGrid voxelize_lidar(const LidarPointCloud& cloud, const SE2& target_from_ego, const OccupancyGridConfig& config) {
  OccupancyGrid grid{config.nx(), config.ny(), config.nz(), {}};
  grid.cells.assign(static_cast<size_t>(grid.nx) * grid.ny * grid.nz, 0);
  const auto& R = cloud.lidar2ego_rotation;
  const auto& t = cloud.lidar2ego_translation;
  for (size_t k = 0; k < cloud.size(); ++k) {
    const float* p = &cloud.points[4 * k];
    double ex = R[0] * p[0] + R[1] * p[1] + R[2] * p[2] + t[0];
    double ey = R[3] * p[0] + R[4] * p[1] + R[5] * p[2] + t[1];
    double z = R[6] * p[0] + R[7] * p[1] + R[8] * p[2] + t[2];
    Vec2 xy = target_from_ego.apply({ex, ey});
    // Written so that NaN fails every test and is dropped.
    if (!(xy.x >= config.x_min && xy.x < config.x_max && xy.y >= config.y_min && xy.y < config.y_max &&
          z >= config.z_min && z < config.z_max))
      continue;
    // min() guards the rounding of a point a hair below the upper bound.
    int ix = std::min(grid.nx - 1, static_cast<int>((xy.x - config.x_min) / config.voxel_size));
    int iy = std::min(grid.ny - 1, static_cast<int>((xy.y - config.y_min) / config.voxel_size));
    int iz = std::min(grid.nz - 1, static_cast<int>((z - config.z_min) / config.voxel_size));
    grid.cells[grid.index(ix, iy, iz)] = 1;
  }
  return grid;
}

std::vector<uint8_t> corridor_mask(const Trajectory& path, const OccupancyGridConfig& config) {
  for (const SE2& p : path.poses)
    require(std::isfinite(p.x) && std::isfinite(p.y), "corridor mask: non-finite trajectory point ({}, {})", p.x, p.y);
  std::vector<Vec2> points{{0, 0}};
  for (const SE2& p : path.poses) points.push_back(p.position());
  double w = config.corridor_half_width_m;
  std::vector<Cell> polygon;
  for (const Vec2& p : points) polygon.push_back(snap(config, p.x, p.y + w));
  for (auto it = points.rbegin(); it != points.rend(); ++it) polygon.push_back(snap(config, it->x, it->y - w));
  Ring ring;
  for (const Cell& c : polygon) ring.emplace_back(static_cast<double>(c.ix), static_cast<double>(c.iy));

  int nx = config.nx(), ny = config.ny();
  std::vector<uint8_t> mask(static_cast<size_t>(nx) * ny, 0);
  for (int ix = 0; ix < nx; ++ix) {
    for (int iy = 0; iy < ny; ++iy) {
      Cell cell{ix, iy};
      bool inside = point_in_ring(ring, {static_cast<double>(ix), static_cast<double>(iy)});
      for (size_t k = 0; k < polygon.size() && !inside; ++k)
        inside = on_segment(cell, polygon[k], polygon[(k + 1) % polygon.size()]);
      mask[static_cast<size_t>(ix) * ny + iy] = inside;
    }
  }
  return mask;
}

void apply_corridor(OccupancyGrid& grid, const std::vector<uint8_t>& mask) {
  require(mask.size() == static_cast<size_t>(grid.nx) * grid.ny, "corridor mask has {} cells, the grid {} x {}",
          mask.size(), grid.nx, grid.ny);
  for (int ix = 0; ix < grid.nx; ++ix)
    for (int iy = 0; iy < grid.ny; ++iy)
      if (!mask[static_cast<size_t>(ix) * grid.ny + iy])
        for (int iz = 0; iz < grid.nz; ++iz) grid.cells[grid.index(ix, iy, iz)] = 0;
}

OccupancyGrid occupancy_target(const LidarPointCloud& cloud, const SE2& target_from_ego, const Trajectory& path,
                               const OccupancyGridConfig& config) {
  OccupancyGrid grid = voxelize_lidar(cloud, target_from_ego, config);
  if (config.corridor_mask) apply_corridor(grid, corridor_mask(path, config));
  return grid;
}

}  // namespace sgdrive
