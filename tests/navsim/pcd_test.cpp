// PCD files written by numpy in the layout nuPlan's PointCloud.save writes (a comment line, the
// header keys in order, binary rows, trailing garbage), and broken ones.
#include "navsim/pcd.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "common/error.h"
#include "fixtures.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;

constexpr const char* kScript = R"(
import sys, numpy as np
out = sys.argv[1]
row = np.dtype([('x', '<f4'), ('y', '<f4'), ('z', '<f4'), ('intensity', '<f4'), ('ring', '<u2'), ('lidar_info', '<i1'), ('t', '<f8')])
points = np.zeros(3, dtype=row)
points['x'] = [1.5, -2.25, 100.125]; points['y'] = [0.5, 3.0, -7.75]; points['z'] = [0.25, 1.0, 2.0]
points['intensity'] = [10, 20, 30]; points['ring'] = [0, 31, 65535]; points['lidar_info'] = [-1, 0, 127]; points['t'] = [0.0, 0.05, 1e-3]
def write(name, header, body):
    with open(f'{out}/{name}.pcd', 'wb') as f:
        f.write(header.encode() + body)
good = ('# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z intensity ring lidar_info t\n'
        'SIZE 4 4 4 4 2 1 8\nTYPE F F F F U I F\nCOUNT 1 1 1 1 1 1 1\nWIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA binary\n')
write('good', good, points.tobytes() + b'\0\0\0')
write('short', good, points.tobytes()[:-5])
write('count', good.replace('COUNT 1 1 1 1 1 1 1', 'COUNT 1 1 1 1 1 1 2'), points.tobytes())
write('ascii', good.replace('DATA binary', 'DATA ascii'), b'1 2 3\n')
write('fields', good.replace('SIZE 4 4 4 4 2 1 8', 'SIZE 4 4 4 4 2 1'), points.tobytes())
write('type', good.replace('TYPE F F F F U I F', 'TYPE F F F F U I X'), points.tobytes())
write('points', good.replace('POINTS 3', 'POINTS many'), points.tobytes())
write('huge', good.replace('POINTS 3', 'POINTS 99999999999'), points.tobytes())
write('nodata', good.replace('DATA binary\n', ''), b'')
)";

fs::path fixtures() {
  static const fs::path dir = python_fixtures("pcd", kScript);
  return dir;
}

std::string path(const std::string& name) { return (fixtures() / (name + ".pcd")).string(); }

TEST(Pcd, ReadsNuplanLayoutWithMixedTypes) {
  const PointCloud cloud = load_pcd(path("good"));
  ASSERT_EQ(cloud.points, 3u);
  ASSERT_EQ(cloud.fields.size(), 7u);
  const size_t x = *cloud.field("x"), ring = *cloud.field("ring"), info = *cloud.field("lidar_info"), t = *cloud.field("t");
  EXPECT_EQ(cloud.at(2, x), 100.125);
  EXPECT_EQ(cloud.at(1, *cloud.field("y")), 3.0);
  EXPECT_EQ(cloud.at(2, *cloud.field("intensity")), 30.0);
  EXPECT_EQ(cloud.at(2, ring), 65535.0);
  EXPECT_EQ(cloud.at(0, info), -1.0);
  EXPECT_EQ(cloud.at(1, t), 0.05);
  EXPECT_FALSE(cloud.field("time_delta"));
}

TEST(Pcd, BrokenHeadersNameFileAndField) {
  const std::pair<const char*, const char*> cases[] = {
      {"short", "POINTS says 3 points of 27 bytes"}, {"count", "COUNT of field t is 2"},
      {"ascii", "only binary is read"},               {"fields", "list 7, 6, 7 and 7 entries"},
      {"type", "field t has TYPE X"},                  {"points", "'many' is not a non-negative integer"},
      {"huge", "POINTS says 99999999999 points"},      {"nodata", "ends before its DATA line"}};
  for (const auto& [name, needle] : cases) {
    try {
      load_pcd(path(name));
      ADD_FAILURE() << name << ": no error";
    } catch (const Error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(path(name)), std::string::npos) << what;
      EXPECT_NE(what.find(needle), std::string::npos) << what;
    }
  }
}

TEST(Pcd, CorruptedFilesFailCleanly) {
  std::ifstream in(path("good"), std::ios::binary);
  const std::string good((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  expect_clean_failures(good, 7, 3000, [](const std::string& bytes) { parse_pcd(bytes, "corrupt.pcd"); });
}

}  // namespace
}  // namespace sgdrive
