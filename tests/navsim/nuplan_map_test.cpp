// The nuPlan GeoPackage maps that tests/navsim/fixtures/navsim_download.py writes with Python's
// sqlite3 and hand-packed WKB, read back through nuPlan's maps-root layout; then broken copies.
#include "navsim/nuplan_map.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "common/error.h"
#include "fixtures.h"
#include "scene/sqlite.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;
constexpr double X0 = 664000.0, Y0 = 3997000.0;

const Map& vegas() {
  static const std::unique_ptr<Map> map = read_nuplan_map(
      nuplan_map_file((navsim_download() / "maps").string(), "us-nv-las-vegas-strip"), "us-nv-las-vegas-strip");
  return *map;
}

TEST(NuplanMap, FindsTheFileAsGpkgMapsDbDoes) {
  const std::string root = (navsim_download() / "maps").string();
  EXPECT_EQ(nuplan_map_file(root, "us-ma-boston"), root + "/us-ma-boston/9.12.1817/map.gpkg");
  EXPECT_THROW(nuplan_map_file(root, "us-nv-las-vegas"), Error);
  EXPECT_THROW(nuplan_map_file(root, "us-ma-boston", "nuplan-maps-v9.9"), Error);
}

TEST(NuplanMap, ReadsLanesAndTheirNeighbours) {
  const Map& map = vegas();
  ASSERT_EQ(map.lanes.size(), 4u);
  const Lane& l1 = *map.lane(1);
  EXPECT_EQ(l1.roadblock_id, 100);  // stored as text '100'
  EXPECT_EQ(l1.lane_index, 0);
  EXPECT_DOUBLE_EQ(l1.speed_limit_mps, 13.4);
  EXPECT_EQ(map.lane(2)->speed_limit_mps, 0);  // NULL: unknown
  EXPECT_EQ(l1.left_neighbor, kNoId);
  EXPECT_EQ(l1.right_neighbor, 2);
  EXPECT_EQ(map.lane(2)->left_neighbor, 1);
  EXPECT_EQ(l1.left_boundary, 600);
  EXPECT_EQ(map.lane(3)->left_boundary, kNoId);
  ASSERT_EQ(l1.polygon.size(), 4u);  // the closing vertex dropped
  EXPECT_EQ(l1.polygon[0].x, X0);
  EXPECT_EQ(l1.polygon[0].y, Y0 + 4);
  ASSERT_EQ(l1.baseline.size(), 3u);
  EXPECT_EQ(l1.baseline.points()[1].x, X0 + 25);
  EXPECT_EQ(l1.successors, std::vector<MapId>{10});
  EXPECT_EQ(map.lane(3)->predecessors, std::vector<MapId>{10});
  EXPECT_EQ(map.roadblock(100)->lane_ids, (std::vector<MapId>{1, 2}));
}

TEST(NuplanMap, ReadsConnectorsStopLinesAndAreas) {
  const Map& map = vegas();
  const LaneConnector& c10 = *map.lane_connector(10);
  EXPECT_EQ(c10.exit_lane, 1);
  EXPECT_EQ(c10.entry_lane, 3);
  EXPECT_EQ(c10.roadblock_connector_id, 200);
  EXPECT_TRUE(c10.has_traffic_light);
  EXPECT_EQ(c10.stop_line_ids, std::vector<MapId>{400});  // 401 is listed but its baseline misses it
  EXPECT_EQ(c10.turn, TurnType::straight);
  EXPECT_EQ(c10.polygon.size(), 4u);
  const LaneConnector& c11 = *map.lane_connector(11);
  EXPECT_FALSE(c11.has_traffic_light);
  EXPECT_EQ(c11.speed_limit_mps, 0);
  EXPECT_EQ(c11.baseline.size(), 3u);
  const RoadblockConnector& r = *map.roadblock_connector(200);
  EXPECT_EQ(r.from_roadblock, 100);
  EXPECT_EQ(r.to_roadblock, 101);
  EXPECT_EQ(r.intersection_id, 300);
  EXPECT_EQ(r.lane_connector_ids, (std::vector<MapId>{10, 11}));
  EXPECT_EQ(map.roadblock(100)->successors, std::vector<MapId>{200});
  ASSERT_EQ(map.stop_lines.size(), 2u);
  EXPECT_EQ(map.stop_lines[0].type, StopLineType::traffic_light);
  EXPECT_EQ(map.stop_lines[1].type, StopLineType::stop_sign);
  ASSERT_EQ(map.boundaries.size(), 3u);
  // nuPlan's boundary_type_fid codes are not sgdrive's: only maps sgdrive wrote carry line types.
  EXPECT_EQ(map.boundary(600)->type, BoundaryType::lane_dashed);
  EXPECT_EQ(map.size(MapLayer::intersection), 1u);
  EXPECT_EQ(map.size(MapLayer::crosswalk), 1u);
  EXPECT_EQ(map.size(MapLayer::walkway), 1u);
  EXPECT_EQ(map.carpark_areas.at(0).polygon.size(), 4u);  // its hole dropped
  EXPECT_EQ(map.proximal({X0 + 60, Y0 + 4}, 1.0, MapLayer::lane_connector), (std::vector<MapId>{10, 11}));
  EXPECT_EQ(map.containing({X0 + 10, Y0 + 5}, MapLayer::lane), std::vector<MapId>{1});
}

TEST(NuplanMap, ConvertsLongitudeLatitudeLayersToTheMetaUtmZone) {
  // Vertices stored at (103.7876, 1.2995) and (103.7878, 1.2997); UTM 48N values from PROJ 9.1.1.
  const std::unique_ptr<Map> map =
      read_nuplan_map(nuplan_map_file((navsim_download() / "maps").string(), "sg-one-north"), "sg-one-north");
  const Ring& ring = map->lane(7)->polygon;
  ASSERT_EQ(ring.size(), 4u);
  EXPECT_NEAR(ring[0].x, 365114.576601, 1e-6);
  EXPECT_NEAR(ring[0].y, 143666.410822, 1e-6);
  EXPECT_NEAR(ring[2].x, 365136.841530, 1e-6);
  EXPECT_NEAR(ring[2].y, 143688.511242, 1e-6);
}

TEST(NuplanMap, EmptyLayersMakeAnEmptyMap) {
  const std::unique_ptr<Map> map =
      read_nuplan_map(nuplan_map_file((navsim_download() / "maps").string(), "us-ma-boston"), "us-ma-boston");
  EXPECT_EQ(map->lanes.size(), 0u);
  EXPECT_EQ(map->name, "us-ma-boston");
}

// A copy of the Las Vegas map with `sql` applied: reading it must fail naming the file and `field`.
void expect_broken(const std::string& sql, const std::string& field) {
  const fs::path good = nuplan_map_file((navsim_download() / "maps").string(), "us-nv-las-vegas-strip");
  const fs::path copy = navsim_download() / "broken.gpkg";
  fs::copy_file(good, copy, fs::copy_options::overwrite_existing);
  {
    SqliteConnection db(copy.string(), copy.string(), SQLITE_OPEN_READWRITE, "GeoPackage");
    db.exec(sql);
  }
  try {
    read_nuplan_map(copy.string(), "broken");
    ADD_FAILURE() << sql << ": no error";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(copy.string()), std::string::npos) << message;
    EXPECT_NE(message.find(field), std::string::npos) << message;
  }
}

// A copy of the Las Vegas map with `sql` applied, read.
std::unique_ptr<Map> read_changed(const std::string& sql) {
  const fs::path good = nuplan_map_file((navsim_download() / "maps").string(), "us-nv-las-vegas-strip");
  const fs::path copy = navsim_download() / "changed.gpkg";
  fs::copy_file(good, copy, fs::copy_options::overwrite_existing);
  {
    SqliteConnection db(copy.string(), copy.string(), SQLITE_OPEN_READWRITE, "GeoPackage");
    db.exec(sql);
  }
  return read_nuplan_map(copy.string(), "changed");
}

TEST(NuplanMap, DanglingReferencesAreRepairedAsNuplansLazyReaderLivesWithThem) {
  // A lane of a lane group the map lacks, and one without a baseline (and the connector into it).
  const auto a = read_changed("UPDATE lanes_polygons SET lane_group_fid = '999' WHERE fid = 2;"
                              "DELETE FROM baseline_paths WHERE lane_fid = 3");
  EXPECT_EQ(a->lane(2), nullptr);
  EXPECT_EQ(a->lane(3), nullptr);
  EXPECT_EQ(a->lane_connector(10), nullptr);  // 1 -> 3
  EXPECT_EQ(a->lane_connector(11), nullptr);  // 2 -> 4
  EXPECT_NE(a->lane(1), nullptr);
  EXPECT_EQ(a->lane(1)->right_neighbor, kNoId);
  // Stop lines and an intersection the map lacks: the names go, the objects stay.
  const auto b = read_changed("UPDATE lane_connectors SET traffic_light_stop_line_fids = '77, 400' WHERE fid = 10;"
                              "DELETE FROM intersections");
  EXPECT_EQ(b->lane_connector(10)->stop_line_ids, std::vector<MapId>{400});
  EXPECT_EQ(b->roadblock_connector(200)->intersection_id, kNoId);
}

TEST(NuplanMap, BrokenMapsNameTheFileAndField) {
  expect_broken("DROP TABLE meta", "meta");
  expect_broken("DELETE FROM meta WHERE key = 'projectedCoordSystem'", "projectedCoordSystem");
  expect_broken("UPDATE meta SET value = 'EPSG:3857' WHERE key = 'projectedCoordSystem'", "EPSG:3857");
  expect_broken("DROP TABLE stop_polygons", "stop_polygons");
  expect_broken("ALTER TABLE lanes_polygons DROP COLUMN lane_index", "lane_index");
  expect_broken("UPDATE lanes_polygons SET lane_group_fid = 'north' WHERE fid = 2", "lane_group_fid");
  expect_broken("UPDATE lanes_polygons SET lane_fid = 9 WHERE fid = 2", "lane_fid");
  expect_broken("UPDATE gpkg_geometry_columns SET srs_id = 0 WHERE table_name = 'crosswalks'", "crosswalks");
  // A polygon whose ring count promises more rings than the blob holds.
  expect_broken("UPDATE intersections SET geom = substr(geom, 1, 13) || x'05000000' || substr(geom, 18)",
                "layer 'intersections' feature 300");
}

}  // namespace
}  // namespace sgdrive
