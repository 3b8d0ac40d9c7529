// Geometry blobs of a GeoPackage (nuPlan's map.gpkg, docs/reference/navsim.md §11.2): the GeoPackage binary
// header (magic "GP", version, flags, SRS id, optional envelope) followed by well-known binary
// (WKB: points, line strings, polygons and their multi- forms; ISO Z, M and ZM variants are read
// and their extra ordinates dropped). Every count is checked against the bytes that remain, so a
// corrupt blob is an Error naming `where` and the byte offset, never an oversized allocation.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "geometry/polygon.h"

namespace sgdrive {

struct GpkgPolygon {
  Ring exterior;  // as stored: the closing vertex repeated
  std::vector<Ring> holes;
};

struct GpkgGeometry {
  enum class Type { empty, point, line_string, polygon, multi_point, multi_line_string, multi_polygon };
  Type type = Type::empty;
  int32_t srs_id = 0;
  std::vector<Vec2> points;                // point, multi_point
  std::vector<std::vector<Vec2>> lines;    // line_string (one), multi_line_string
  std::vector<GpkgPolygon> polygons;       // polygon (one), multi_polygon
};

GpkgGeometry parse_gpkg_geometry(const std::string& blob, const std::string& where);

}  // namespace sgdrive
