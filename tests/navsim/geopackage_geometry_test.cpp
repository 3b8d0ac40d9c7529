// GeoPackage geometry blobs packed by hand in Python (struct, both byte orders, envelopes, Z
// ordinates), then corrupted ones.
#include "navsim/geopackage_geometry.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>

#include "common/error.h"
#include "fixtures.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;

constexpr const char* kScript = R"(
import struct, sys
def header(little=True, envelope=0, empty=False, srs=32611):
    flags = (1 if little else 0) | (envelope << 1) | (0x10 if empty else 0)
    e = '<' if little else '>'
    env = {0: b'', 1: struct.pack(e + '4d', 0, 1, 0, 1), 2: struct.pack(e + '6d', 0, 1, 0, 1, 0, 0)}[envelope]
    return b'GP' + bytes([0, flags]) + struct.pack(e + 'i', srs) + env
def wkb(kind, body, little=True, z=False):
    e = '<' if little else '>'
    return bytes([1 if little else 0]) + struct.pack(e + 'I', kind + (1000 if z else 0)) + body
def coords(points, little=True, z=False):
    e = '<' if little else '>'
    out = struct.pack(e + 'I', len(points))
    for p in points:
        out += struct.pack(e + ('3d' if z else '2d'), *(p + ((7.0,) if z else ())))
    return out
ring = [(664000.5, 3997000.25), (664010.5, 3997000.25), (664010.5, 3997005.25), (664000.5, 3997000.25)]
hole = [(664001.0, 3997001.0), (664002.0, 3997001.0), (664002.0, 3997002.0), (664001.0, 3997001.0)]
blobs = {
  'point': header() + wkb(1, struct.pack('<2d', 1.5, -2.5)),
  'line_big_endian_envelope': header(False, 1) + wkb(2, coords([(0.0, 0.0), (3.0, 4.0), (6.0, 8.5)], False), False),
  'polygon_with_hole': header(True, 2) + wkb(3, struct.pack('<I', 2) + coords(ring) + coords(hole)),
  'polygon_z': header() + wkb(3, struct.pack('<I', 1) + coords(ring, True, True), True, True),
  'multipolygon': header() + wkb(6, struct.pack('<I', 2) + wkb(3, struct.pack('<I', 1) + coords(ring)) + wkb(3, struct.pack('<I', 1) + coords(hole))),
  'multiline': header() + wkb(5, struct.pack('<I', 1) + wkb(2, coords([(1.0, 1.0), (2.0, 2.0)]))),
  'empty': header(empty=True) + wkb(3, struct.pack('<I', 0)),
  'bad_magic': b'XP' + header()[2:] + wkb(1, struct.pack('<2d', 1, 2)),
  'ring_count_too_big': header() + wkb(3, struct.pack('<I', 100000)),
  'point_count_too_big': header() + wkb(2, struct.pack('<I', 2**31)),
  'unclosed_ring': header() + wkb(3, struct.pack('<I', 1) + coords(ring[:3] + [(1.0, 1.0)])),
  'unknown_type': header() + wkb(7, struct.pack('<I', 0)),
  'short_points': (header() + wkb(2, coords([(0.0, 0.0), (3.0, 4.0)])))[:-5],
  'truncated': header()[:6],
  'trailing': header() + wkb(1, struct.pack('<2d', 1, 2)) + b'xx',
}
with open(sys.argv[1] + '/blobs.txt', 'w') as f:
    for name, blob in blobs.items():
        f.write(name + ' ' + blob.hex() + '\n')
)";

std::map<std::string, std::string> blobs() {
  static const std::map<std::string, std::string> all = [] {
    const fs::path dir = python_fixtures("gpkg", kScript);
    std::map<std::string, std::string> out;
    std::ifstream in(dir / "blobs.txt");
    std::string name, hex;
    while (in >> name >> hex) {
      std::string bytes;
      for (size_t i = 0; i + 1 < hex.size(); i += 2) bytes.push_back(char(std::stoi(hex.substr(i, 2), nullptr, 16)));
      out[name] = bytes;
    }
    fs::remove_all(dir);
    return out;
  }();
  return all;
}

GpkgGeometry parse(const std::string& name) { return parse_gpkg_geometry(blobs().at(name), name); }

TEST(GeoPackageGeometry, ReadsWhatWasPacked) {
  using T = GpkgGeometry::Type;
  GpkgGeometry point = parse("point");
  EXPECT_EQ(point.type, T::point);
  EXPECT_EQ(point.srs_id, 32611);
  EXPECT_EQ(point.points.at(0).x, 1.5);
  EXPECT_EQ(point.points.at(0).y, -2.5);

  GpkgGeometry line = parse("line_big_endian_envelope");
  ASSERT_EQ(line.type, T::line_string);
  ASSERT_EQ(line.lines.at(0).size(), 3u);
  EXPECT_EQ(line.lines[0][2].y, 8.5);

  GpkgGeometry polygon = parse("polygon_with_hole");
  ASSERT_EQ(polygon.type, T::polygon);
  ASSERT_EQ(polygon.polygons.size(), 1u);
  EXPECT_EQ(polygon.polygons[0].exterior.size(), 4u);
  EXPECT_EQ(polygon.polygons[0].exterior[1].x, 664010.5);
  ASSERT_EQ(polygon.polygons[0].holes.size(), 1u);
  EXPECT_EQ(polygon.polygons[0].holes[0][2].y, 3997002.0);

  GpkgGeometry z = parse("polygon_z");  // the Z ordinate (7.0) is dropped
  EXPECT_EQ(z.polygons.at(0).exterior[2].y, 3997005.25);

  GpkgGeometry multi = parse("multipolygon");
  EXPECT_EQ(multi.type, T::multi_polygon);
  EXPECT_EQ(multi.polygons.size(), 2u);
  EXPECT_EQ(parse("multiline").lines.at(0).at(1).x, 2.0);
  EXPECT_EQ(parse("empty").type, T::empty);
}

TEST(GeoPackageGeometry, CorruptBlobsNameWhereAndWhat) {
  const std::map<std::string, std::string> expected = {
      {"bad_magic", "no 'GP' magic"},         {"ring_count_too_big", "100000 rings cannot fit"},
      {"point_count_too_big", "cannot fit"},  {"unclosed_ring", "is not closed"},
      {"unknown_type", "WKB geometry type 7"}, {"truncated", "truncated geometry"},
      {"short_points", "2 points cannot fit in the 27 bytes left"},
      {"trailing", "2 bytes after the geometry"}};
  for (const auto& [name, needle] : expected) {
    try {
      parse(name);
      ADD_FAILURE() << name << ": no error";
    } catch (const Error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(name + ": byte"), std::string::npos) << what;
      EXPECT_NE(what.find(needle), std::string::npos) << what;
    }
  }
}

// Every truncation and thousands of single-byte corruptions load or give sgdrive's Error.
TEST(GeoPackageGeometry, CorruptedBlobsFailCleanly) {
  expect_clean_failures(blobs().at("multipolygon"), 99, 5000, [](const std::string& bytes) { parse_gpkg_geometry(bytes, "corrupt"); });
}

}  // namespace
}  // namespace sgdrive
