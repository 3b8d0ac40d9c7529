// UTM coordinates against PROJ 9.1.1 (`cs2cs -d 6 EPSG:4326 EPSG:326zz`, run once by hand; the
// values are copied below), and the coordinate-system names nuPlan's maps may carry.
#include "navsim/map_projection.h"

#include <gtest/gtest.h>

#include "common/error.h"

namespace sgdrive {
namespace {

TEST(MapProjection, AgreesWithProjToAMicrometre) {
  struct Case {
    double lat, lon;
    int zone;
    bool south;
    double easting, northing;
  };
  const Case cases[] = {
      {36.1147, -115.1728, 11, false, 664450.975062, 3998216.335324},  // Las Vegas strip
      {36.0, -114.0, 11, false, 770421.370010, 3988111.962343},        // near the zone's edge
      {40.4406, -79.9959, 17, false, 585156.962306, 4477145.419980},   // Pittsburgh
      {42.3601, -71.0589, 19, false, 330448.106479, 4691812.059469},   // Boston
      {1.2995, 103.7876, 48, false, 365114.576601, 143666.410822},     // one-north, Singapore
      {-33.8688, 151.2093, 56, true, 334368.633648, 6250948.345385},   // a southern zone
  };
  for (const Case& c : cases) {
    const Vec2 p = wgs84_to_utm({c.lon, c.lat}, c.zone, c.south);
    EXPECT_NEAR(p.x, c.easting, 1e-6) << c.lat << ", " << c.lon;
    EXPECT_NEAR(p.y, c.northing, 1e-6) << c.lat << ", " << c.lon;
  }
}

TEST(MapProjection, ReadsTheNamesOfWgs84AndItsUtmZones) {
  EXPECT_EQ(parse_crs("EPSG:32611")->epsg(), 32611);
  EXPECT_EQ(parse_crs("epsg:4326")->kind, Crs::Kind::wgs84_geographic);
  EXPECT_EQ(parse_crs("+proj=utm +zone=48 +datum=WGS84 +units=m +no_defs")->epsg(), 32648);
  EXPECT_EQ(parse_crs("+proj=utm +zone=56 +south +ellps=WGS84")->epsg(), 32756);
  EXPECT_EQ(parse_crs("+proj=longlat +datum=WGS84 +no_defs")->epsg(), 4326);
  // WKT: the CRS's own id comes last, after those of its datum and units.
  EXPECT_EQ(parse_crs(R"(PROJCS["WGS 84 / UTM zone 17N",GEOGCS["WGS 84",DATUM["WGS_1984",SPHEROID["WGS 84",6378137,)"
                      R"(298.257223563,AUTHORITY["EPSG","7030"]],AUTHORITY["EPSG","6326"]],AUTHORITY["EPSG","4326"]],)"
                      R"(UNIT["metre",1,AUTHORITY["EPSG","9001"]],AUTHORITY["EPSG","32617"]])")
                ->epsg(),
            32617);
  EXPECT_FALSE(parse_crs("EPSG:3857"));                         // web Mercator
  EXPECT_FALSE(parse_crs("+proj=utm +zone=11 +ellps=GRS80"));    // another datum
  EXPECT_FALSE(parse_crs("+proj=utm +zone=61 +datum=WGS84"));
  EXPECT_FALSE(parse_crs("local pixels"));
}

TEST(MapProjection, ConvertsGeographicToUtmAndNothingElse) {
  const Crs lon_lat = *crs_from_epsg(4326), zone11 = *crs_from_epsg(32611), zone12 = *crs_from_epsg(32612);
  const Vec2 p = convert({-115.1728, 36.1147}, lon_lat, zone11);
  EXPECT_NEAR(p.x, 664450.975062, 1e-6);
  EXPECT_EQ(convert({1.0, 2.0}, zone11, zone11).x, 1.0);
  EXPECT_THROW(convert({1.0, 2.0}, zone11, zone12), Error);
  EXPECT_THROW(convert({1.0, 2.0}, zone11, lon_lat), Error);
}

}  // namespace
}  // namespace sgdrive
