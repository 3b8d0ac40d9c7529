// The occupancy ground truth of SGDrive's scene queries (docs/reference/sgdrive.md §6.1): the frame's LiDAR
// voxelised into a binary grid ahead of the ego, then cleared outside a corridor around the
// ground-truth future path (the paper's ego-motion-adaptive scene perception).
#pragma once

#include <cstdint>
#include <vector>

#include "common/config.h"
#include "geometry/se2.h"
#include "scene/frame.h"
#include "scene/scene.h"

namespace sgdrive {

// §6.1 defaults: x ∈ [0, 50) forward, y ∈ [-25, 25), z ∈ [-4, 4), 0.5 m voxels → 100 × 100 × 16;
// corridor ±10 m in y. Each extent must be a whole number of voxels.
struct OccupancyGridConfig {
  double x_min = 0, x_max = 50;
  double y_min = -25, y_max = 25;
  double z_min = -4, z_max = 4;
  double voxel_size = 0.5;
  double corridor_half_width_m = 10;
  bool corridor_mask = true;  // false keeps the whole grid (no corridor)
  int nx() const;
  int ny() const;
  int nz() const;
};
void read_config(ConfigReader& reader, OccupancyGridConfig& config);

// A binary voxel grid, flat [x][y][z]: index (ix·ny + iy)·nz + iz, ix forward (the decoder's H),
// iy to the left from y_min (its W), iz up from z_min. 1 = occupied.
struct OccupancyGrid {
  int nx = 0, ny = 0, nz = 0;
  std::vector<uint8_t> cells;
  size_t index(int ix, int iy, int iz) const { return (static_cast<size_t>(ix) * ny + iy) * nz + iz; }
  uint8_t at(int ix, int iy, int iz) const { return cells[index(ix, iy, iz)]; }
  size_t occupied() const;
};

// Marks each voxel holding at least one point. Points are taken from the LiDAR frame into the
// cloud's ego frame (lidar2ego), then by the planar `target_from_ego` (identity: the cloud's own
// ego frame) into the grid's frame; those outside the half-open ranges (and non-finite ones) are
// dropped. Voxel index = floor((p − min) / voxel_size).
OccupancyGrid voxelize_lidar(const LidarPointCloud& cloud, const SE2& target_from_ego, const OccupancyGridConfig& config);

// The corridor as a BEV mask, flat [x][y] (1 = inside): the polygon of the path with the origin
// prepended, its upper edge each point shifted by +half width in y (not along the normal), its lower
// edge each point shifted by −half width, in reverse order. Rasterised as the released code does
// with OpenCV: vertices snapped to cell indices by truncation, and a cell is inside when its index
// point lies inside the snapped polygon or on its boundary.
std::vector<uint8_t> corridor_mask(const Trajectory& path, const OccupancyGridConfig& config);

// Clears every column of the grid whose BEV cell lies outside the mask, at all heights.
void apply_corridor(OccupancyGrid& grid, const std::vector<uint8_t>& mask);

// §6.1 steps 1–2: voxelize_lidar, then the corridor of `path` (the current frame's GT future
// trajectory, also for the future target, §6.1 step 3) when config.corridor_mask is set.
OccupancyGrid occupancy_target(const LidarPointCloud& cloud, const SE2& target_from_ego, const Trajectory& path,
                               const OccupancyGridConfig& config);

}  // namespace sgdrive
