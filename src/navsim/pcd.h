// Point Cloud Data files as nuPlan's PointCloud reads OpenScene's merged LiDAR sweeps
// (`sensor_blobs/<split>/<log>/MergedPointCloud/<token>.pcd`, docs/reference/navsim.md §11.1): a text header
// (VERSION, FIELDS, SIZE, TYPE, COUNT, WIDTH, HEIGHT, VIEWPOINT, POINTS, DATA; `#` lines are
// comments) and binary rows of the fields. As there, every COUNT is 1, DATA is binary, and bytes
// after the last row are ignored. A header that disagrees with itself or with the bytes that
// follow is an Error naming the file and the field.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace sgdrive {

struct PointCloud {
  std::vector<std::string> fields;  // e.g. x, y, z, intensity, ring, lidar_info
  size_t points = 0;
  std::vector<double> values;       // row-major: point i, field j at values[i * fields.size() + j]

  std::optional<size_t> field(const std::string& name) const;
  double at(size_t point, size_t field) const { return values[point * fields.size() + field]; }
};

PointCloud parse_pcd(const std::string& bytes, const std::string& file);
PointCloud load_pcd(const std::string& path);

// A binary PCD (v0.7) of float32 fields, `values` row-major (point i, field j at i * fields + j).
std::string pcd_binary(const std::vector<std::string>& fields, const std::vector<float>& values);

}  // namespace sgdrive
