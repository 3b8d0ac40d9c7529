#include "features/occupancy_target.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "common/error.h"

namespace sgdrive {
namespace {

LidarPointCloud cloud_of(const std::vector<std::array<float, 3>>& points) {
  LidarPointCloud c;  // identity lidar2ego
  for (const auto& p : points)
    for (float v : {p[0], p[1], p[2], 0.5f}) c.points.push_back(v);
  return c;
}

OccupancyGridConfig no_corridor() {
  OccupancyGridConfig c;
  c.corridor_mask = false;
  return c;
}

// A straight path 2.5 m per waypoint: x = 2.5 … 20 m, y = 0.
Trajectory straight_path() {
  Trajectory t;
  for (int k = 1; k <= 8; ++k) t.poses.emplace_back(2.5 * k, 0, 0);
  return t;
}

TEST(OccupancyGrid, DefaultGridIs100By100By16) {
  OccupancyGridConfig c;
  EXPECT_EQ(c.nx(), 100);
  EXPECT_EQ(c.ny(), 100);
  EXPECT_EQ(c.nz(), 16);
}

TEST(OccupancyGrid, VoxelIndexOfHandPlacedPoints) {
  // floor((p − (0, −25, −4)) / 0.5): (0.1, −24.9, −3.9) → (0, 0, 0); (49.9, 24.9, 3.9) → (99, 99, 15);
  // (10.26, 0.74, 0.2) → (20, 51, 8).
  OccupancyGrid g = voxelize_lidar(cloud_of({{0.1f, -24.9f, -3.9f}, {49.9f, 24.9f, 3.9f}, {10.26f, 0.74f, 0.2f},
                                             {10.3f, 0.9f, 0.4f}}),  // the same voxel as the third
                                   SE2(), no_corridor());
  ASSERT_EQ(g.cells.size(), 160000u);
  EXPECT_EQ(g.occupied(), 3u);
  EXPECT_EQ(g.at(0, 0, 0), 1);
  EXPECT_EQ(g.at(99, 99, 15), 1);
  EXPECT_EQ(g.at(20, 51, 8), 1);
  EXPECT_EQ(g.cells[(20 * 100 + 51) * 16 + 8], 1);  // the documented flat [x][y][z] order
}

TEST(OccupancyGrid, PointsOutOfRangeAreDropped) {
  float nan = std::numeric_limits<float>::quiet_NaN();
  OccupancyGrid g = voxelize_lidar(cloud_of({{-0.01f, 0, 0}, {50.0f, 0, 0}, {10, 25.0f, 0}, {10, -25.01f, 0},
                                             {10, 0, 4.0f}, {10, 0, -4.01f}, {nan, 0, 0}, {10, 0, nan}}),
                                   SE2(), no_corridor());
  EXPECT_EQ(g.occupied(), 0u);
}

TEST(OccupancyGrid, LidarToEgoAndTargetTransformsAreApplied) {
  // A LiDAR 1.5 m ahead of the rear axle and 1.9 m up: (0, 0, −1.9) is the ground at (1.5, 0, 0)
  // → voxel (3, 50, 8).
  LidarPointCloud mounted = cloud_of({{0, 0, -1.9f}});
  mounted.lidar2ego_translation = {1.5, 0, 1.9};
  OccupancyGrid g = voxelize_lidar(mounted, SE2(), no_corridor());
  EXPECT_EQ(g.occupied(), 1u);
  EXPECT_EQ(g.at(3, 50, 8), 1);

  // A LiDAR yawed +90°: its x axis is the ego's y axis, so (1, 0, 0) is the ego point (0, 1, 0)
  // → voxel (0, 52, 8).
  LidarPointCloud yawed = cloud_of({{1, 0, 0}});
  yawed.lidar2ego_rotation = {0, -1, 0, 1, 0, 0, 0, 0, 1};
  EXPECT_EQ(voxelize_lidar(yawed, SE2(), no_corridor()).at(0, 52, 8), 1);

  // target_from_ego = (5, 2, +90°): the ego point (1, 0) lands at (5, 3) → voxel (10, 56, 8).
  EXPECT_EQ(voxelize_lidar(cloud_of({{1, 0, 0}}), SE2(5, 2, M_PI / 2), no_corridor()).at(10, 56, 8), 1);
}

TEST(OccupancyCorridor, ClearsVoxelsOutsideTenMetresOfTheStraightPath) {
  OccupancyGridConfig c;
  // Kept: within ±10 m in y and between the origin and the last waypoint (x = 20 m).
  // Cleared: |y| = 11 m, and x = 25 m beyond the path's end.
  OccupancyGrid g = occupancy_target(cloud_of({{10, 9, 0}, {10, -9, 0}, {19.9f, 0, 1}, {0.2f, 0, 0},
                                               {10, 11, 0}, {10, -11, 0}, {25, 0, 0}, {10, 0, 3.9f}}),
                                     SE2(), straight_path(), c);
  EXPECT_EQ(g.occupied(), 5u);
  EXPECT_EQ(g.at(20, 68, 8), 1);   // (10, 9)
  EXPECT_EQ(g.at(20, 32, 8), 1);   // (10, −9)
  EXPECT_EQ(g.at(39, 50, 10), 1);  // (19.9, 0, 1)
  EXPECT_EQ(g.at(0, 50, 8), 1);    // (0.2, 0): the prepended origin
  EXPECT_EQ(g.at(20, 50, 15), 1);  // the corridor clears by column, not by height
  EXPECT_EQ(g.at(20, 72, 8), 0);   // (10, 11)
  EXPECT_EQ(g.at(20, 28, 8), 0);   // (10, −11)
  EXPECT_EQ(g.at(50, 50, 8), 0);   // (25, 0)
}

TEST(OccupancyCorridor, RasterisesLikeTheReleasedCode) {
  // Edges at y = ±10 m snap to cells (10 + 25)/0.5 = 70 and (−10 + 25)/0.5 = 30, both inside:
  // y = 10.2 (cell 70) is kept, y = −10.2 (cell 29) is not; x = 20.4 (cell 40, the end vertex) is kept.
  std::vector<uint8_t> mask = corridor_mask(straight_path(), OccupancyGridConfig{});
  ASSERT_EQ(mask.size(), 10000u);
  auto inside = [&](int ix, int iy) { return mask[ix * 100 + iy] == 1; };
  EXPECT_TRUE(inside(20, 70));
  EXPECT_FALSE(inside(20, 71));
  EXPECT_TRUE(inside(20, 30));
  EXPECT_FALSE(inside(20, 29));
  EXPECT_TRUE(inside(40, 50));
  EXPECT_FALSE(inside(41, 50));
  size_t cells = 0;
  for (uint8_t m : mask) cells += m;
  EXPECT_EQ(cells, 41u * 41u);  // rows 0..40 × columns 30..70
}

TEST(OccupancyCorridor, BendsWithATurningPath) {
  // Waypoints (5, 0) then (10, 5): at x = 10 the corridor spans y ∈ [−5, 15].
  Trajectory turn;
  turn.poses = {SE2(5, 0, 0), SE2(10, 5, 0.8)};
  std::vector<uint8_t> mask = corridor_mask(turn, OccupancyGridConfig{});
  auto inside = [&](double x, double y) {
    return mask[static_cast<int>(x / 0.5) * 100 + static_cast<int>((y + 25) / 0.5)] == 1;
  };
  EXPECT_TRUE(inside(10, 14));
  EXPECT_TRUE(inside(10, -4));
  EXPECT_FALSE(inside(10, -6));
  EXPECT_FALSE(inside(10, 16));
  EXPECT_FALSE(inside(0, 14));  // the corridor starts at the origin with ±10 m
}

TEST(OccupancyCorridor, SwitchAndWidth) {
  LidarPointCloud cloud = cloud_of({{10, 15, 0}});
  OccupancyGridConfig c;
  EXPECT_EQ(occupancy_target(cloud, SE2(), straight_path(), c).occupied(), 0u);
  c.corridor_half_width_m = 16;
  EXPECT_EQ(occupancy_target(cloud, SE2(), straight_path(), c).occupied(), 1u);
  c.corridor_half_width_m = 10;
  c.corridor_mask = false;
  EXPECT_EQ(occupancy_target(cloud, SE2(), straight_path(), c).occupied(), 1u);
}

TEST(OccupancyGridConfig, ReadsFieldsAndRejectsBadOnes) {
  OccupancyGridConfig c;
  ConfigReader ok(nlohmann::json::parse(R"({"x_max": 20, "y_min": -10, "y_max": 10, "z_min": -2, "z_max": 2,
                                            "voxel_size": 0.4, "corridor_half_width_m": 5})"),
                  "tiny.json");
  read_config(ok, c);
  EXPECT_EQ(c.nx(), 50);
  EXPECT_EQ(c.ny(), 50);
  EXPECT_EQ(c.nz(), 10);
  for (const char* bad : {R"({"x_max": 50.3})", R"({"voxel_size": 0})", R"({"z_max": -5})", R"({"voxels": 1})"}) {
    OccupancyGridConfig d;
    ConfigReader r(nlohmann::json::parse(bad), "bad.json");
    EXPECT_THROW(read_config(r, d), Error) << bad;
  }
}

}  // namespace
}  // namespace sgdrive
