// The coordinate systems of nuPlan's GeoPackage maps (docs/reference/navsim.md §11.2): nuPlan's reader converts
// every layer from the CRS it is stored in to the UTM zone the `meta` table names
// (projectedCoordSystem). sgdrive understands the two systems such a file can sensibly hold:
// WGS 84 longitude/latitude (EPSG:4326) and WGS 84 / UTM zones (EPSG:326zz north, 327zz south),
// written as "EPSG:n", a PROJ string ("+proj=utm +zone=11 +datum=WGS84") or WKT naming either.
#pragma once

#include <optional>
#include <string>

#include "geometry/se2.h"

namespace sgdrive {

struct Crs {
  enum class Kind { wgs84_geographic, wgs84_utm };
  Kind kind = Kind::wgs84_utm;
  int zone = 0;        // UTM zone 1..60
  bool south = false;  // southern hemisphere (false northing 10 000 km)
  int epsg() const { return kind == Kind::wgs84_geographic ? 4326 : (south ? 32700 : 32600) + zone; }
  bool operator==(const Crs& o) const { return epsg() == o.epsg(); }
};

// nullopt for anything else (another datum or projection).
std::optional<Crs> crs_from_epsg(int code);
std::optional<Crs> parse_crs(const std::string& text);

// WGS 84 longitude/latitude in degrees to UTM easting/northing in metres: Krüger's series to
// sixth order in the third flattening (Karney, "Transverse Mercator with an accuracy of a few
// nanometers", J. Geodesy 2011), which agrees with PROJ's default tmerc well below a millimetre
// inside a zone.
Vec2 wgs84_to_utm(Vec2 lon_lat_deg, int zone, bool south);

// Converts a point between two systems this file understands; throws Error for a pair it cannot
// convert (UTM to geographic or between zones: nuPlan's files never need it).
Vec2 convert(Vec2 p, const Crs& from, const Crs& to);

}  // namespace sgdrive
