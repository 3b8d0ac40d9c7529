#include "navsim/gpkg_writer.h"

#include <algorithm>
#include <cstring>

#include "common/atomic_file.h"
#include "common/error.h"
#include "navsim/map_projection.h"
#include "scene/sqlite.h"

namespace sgdrive {
namespace {

void append_u32(std::string& out, uint32_t v) {
  char b[4];
  std::memcpy(b, &v, 4);
  out.append(b, 4);
}
void append_points(std::string& out, const std::vector<Vec2>& points) {
  append_u32(out, uint32_t(points.size()));
  for (const Vec2& p : points) {
    char b[16];
    std::memcpy(b, &p.x, 8);
    std::memcpy(b + 8, &p.y, 8);
    out.append(b, 16);
  }
}
// GeoPackage binary header (version 0, little-endian, no envelope) and the WKB geometry type.
std::string header(int srs_id, uint32_t wkb_type) {
  std::string out = {'G', 'P', '\0', '\x01'};
  const int32_t srs = srs_id;
  char b[4];
  std::memcpy(b, &srs, 4);
  out.append(b, 4);
  out += '\x01';
  append_u32(out, wkb_type);
  return out;
}

// OGC WKT of WGS 84 / UTM zone n (the definition GDAL writes into gpkg_spatial_ref_sys).
std::string utm_wkt(const Crs& crs) {
  return fmt::format(
      R"(PROJCS["WGS 84 / UTM zone {}{}",GEOGCS["WGS 84",DATUM["WGS_1984",SPHEROID["WGS 84",6378137,298.257223563,)"
      R"(AUTHORITY["EPSG","7030"]],AUTHORITY["EPSG","6326"]],PRIMEM["Greenwich",0,AUTHORITY["EPSG","8901"]],)"
      R"(UNIT["degree",0.0174532925199433,AUTHORITY["EPSG","9122"]],AUTHORITY["EPSG","4326"]],)"
      R"(PROJECTION["Transverse_Mercator"],PARAMETER["latitude_of_origin",0],PARAMETER["central_meridian",{}],)"
      R"(PARAMETER["scale_factor",0.9996],PARAMETER["false_easting",500000],PARAMETER["false_northing",{}],)"
      R"(UNIT["metre",1,AUTHORITY["EPSG","9001"]],AXIS["Easting",EAST],AXIS["Northing",NORTH],)"
      R"(AUTHORITY["EPSG","{}"]])",
      crs.zone, crs.south ? 'S' : 'N', 6 * crs.zone - 183, crs.south ? 10000000 : 0, crs.epsg());
}

const char* const kCoreTables = R"sql(
PRAGMA application_id = 1196444487;
PRAGMA user_version = 10300;
CREATE TABLE gpkg_spatial_ref_sys (srs_name TEXT NOT NULL, srs_id INTEGER PRIMARY KEY, organization TEXT NOT NULL,
  organization_coordsys_id INTEGER NOT NULL, definition TEXT NOT NULL, description TEXT);
CREATE TABLE gpkg_contents (table_name TEXT NOT NULL PRIMARY KEY, data_type TEXT NOT NULL, identifier TEXT UNIQUE,
  description TEXT DEFAULT '', last_change DATETIME NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ','now')),
  min_x DOUBLE, min_y DOUBLE, max_x DOUBLE, max_y DOUBLE, srs_id INTEGER);
CREATE TABLE gpkg_geometry_columns (table_name TEXT NOT NULL, column_name TEXT NOT NULL,
  geometry_type_name TEXT NOT NULL, srs_id INTEGER NOT NULL, z TINYINT NOT NULL, m TINYINT NOT NULL,
  CONSTRAINT pk_geom_cols PRIMARY KEY (table_name, column_name));
INSERT INTO gpkg_spatial_ref_sys VALUES ('Undefined cartesian SRS', -1, 'NONE', -1, 'undefined', NULL);
INSERT INTO gpkg_spatial_ref_sys VALUES ('Undefined geographic SRS', 0, 'NONE', 0, 'undefined', NULL);
)sql";

// One layer: CREATE TABLE, its gpkg_contents / gpkg_geometry_columns rows, then rows.
class LayerWriter {
 public:
  LayerWriter(SqliteConnection& db, const std::string& table, const char* geometry, const std::string& columns,
              int srs_id)
      : db_(db) {
    const int n = 1 + (geometry ? 1 : 0) + int(std::count(columns.begin(), columns.end(), ',')) + (columns.empty() ? 0 : 1);
    db.exec(fmt::format("CREATE TABLE \"{}\" (fid INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL{}{}{})", table,
                        geometry ? fmt::format(", geom {}", geometry) : "", columns.empty() ? "" : ", ", columns));
    Query contents(db, "INSERT INTO gpkg_contents(table_name, data_type, identifier, srs_id) VALUES (?, ?, ?, ?)");
    contents.bind(table).bind(std::string(geometry ? "features" : "attributes")).bind(table);
    if (geometry) contents.bind(int64_t(srs_id));
    else contents.bind_null();
    contents.run();
    if (geometry) {
      Query g(db, "INSERT INTO gpkg_geometry_columns VALUES (?, 'geom', ?, ?, 0, 0)");
      g.bind(table).bind(std::string(geometry)).bind(int64_t(srs_id)).run();
    }
    std::string sql = "INSERT INTO \"" + table + "\" VALUES (?";
    for (int i = 1; i < n; ++i) sql += ", ?";
    insert_ = sql + ")";
  }
  // A row: bind every value in column order (fid first), then run.
  Query row() { return Query(db_, insert_); }

 private:
  SqliteConnection& db_;
  std::string insert_;
};

Query& bind_id(Query& q, MapId id) { return id == kNoId ? q.bind_null() : q.bind(int64_t(id)); }
Query& bind_speed(Query& q, double v) { return v > 0 ? q.bind(v) : q.bind_null(); }

int stop_polygon_type(StopLineType t) {  // nuPlan's StopLineType codes (maps_datatypes.py)
  switch (t) {
    case StopLineType::ped_crossing: return 0;
    case StopLineType::stop_sign: return 1;
    case StopLineType::traffic_light: return 2;
    case StopLineType::yield: return 4;
    case StopLineType::other: return 5;
  }
  return 5;
}

std::string id_list(const std::vector<MapId>& ids) {
  std::string out;
  for (MapId id : ids) out += (out.empty() ? "" : ", ") + std::to_string(id);
  return out;
}

void write_layers(SqliteConnection& db, const Map& map, int srs) {
  {
    LayerWriter w(db, "lanes_polygons", "POLYGON",
                  "lane_fid INTEGER, lane_group_fid INTEGER, lane_index INTEGER, left_boundary_fid INTEGER, "
                  "right_boundary_fid INTEGER, speed_limit_mps REAL",
                  srs);
    for (const Lane& l : map.lanes) {
      const std::string geom = gpkg_polygon_blob(l.polygon, srs);
      Query q = w.row();
      q.bind(int64_t(l.id)).bind_blob(geom).bind(int64_t(l.id)).bind(int64_t(l.roadblock_id)).bind(int64_t(l.lane_index));
      bind_id(q, l.left_boundary);
      bind_id(q, l.right_boundary);
      bind_speed(q, l.speed_limit_mps).run();
    }
  }
  {
    LayerWriter w(db, "lane_connectors", nullptr,
                  "exit_lane_fid INTEGER, entry_lane_fid INTEGER, lane_group_connector_fid INTEGER, "
                  "speed_limit_mps REAL, traffic_light_stop_line_fids TEXT, sgdrive_turn_type INTEGER, "
                  "sgdrive_stop_line_fids TEXT",
                  srs);
    for (const LaneConnector& c : map.lane_connectors) {
      require(!c.has_traffic_light || !c.stop_line_ids.empty(),
              "map '{}': lane connector {} has a traffic light but no stop line (nuPlan names the light by its "
              "stop lines)", map.name, c.id);
      Query q = w.row();
      q.bind(int64_t(c.id)).bind(int64_t(c.exit_lane)).bind(int64_t(c.entry_lane));
      bind_id(q, c.roadblock_connector_id);
      bind_speed(q, c.speed_limit_mps)
          .bind(c.has_traffic_light ? id_list(c.stop_line_ids) : std::string())
          .bind(int64_t(c.turn))
          .bind(id_list(c.stop_line_ids))
          .run();
    }
  }
  {
    LayerWriter w(db, "gen_lane_connectors_scaled_width_polygons", "POLYGON",
                  "lane_connector_fid INTEGER, left_boundary_fid INTEGER, right_boundary_fid INTEGER", srs);
    int64_t fid = 1;
    for (const LaneConnector& c : map.lane_connectors) {
      const std::string geom = gpkg_polygon_blob(c.polygon, srs);
      w.row().bind(fid++).bind_blob(geom).bind(int64_t(c.id)).bind_null().bind_null().run();
    }
  }
  {
    LayerWriter w(db, "baseline_paths", "LINESTRING", "lane_fid INTEGER, lane_connector_fid INTEGER", srs);
    int64_t fid = 1;
    for (const Lane& l : map.lanes) {
      const std::string geom = gpkg_line_blob(l.baseline.points(), srs);
      w.row().bind(fid++).bind_blob(geom).bind(int64_t(l.id)).bind_null().run();
    }
    for (const LaneConnector& c : map.lane_connectors) {
      const std::string geom = gpkg_line_blob(c.baseline.points(), srs);
      w.row().bind(fid++).bind_blob(geom).bind_null().bind(int64_t(c.id)).run();
    }
  }
  {
    LayerWriter w(db, "lane_groups_polygons", "POLYGON", "", srs);
    for (const Roadblock& r : map.roadblocks) {
      const std::string geom = gpkg_polygon_blob(r.polygon, srs);
      w.row().bind(int64_t(r.id)).bind_blob(geom).run();
    }
  }
  {
    LayerWriter w(db, "lane_group_connectors", "POLYGON",
                  "from_lane_group_fid INTEGER, to_lane_group_fid INTEGER, intersection_fid INTEGER", srs);
    for (const RoadblockConnector& r : map.roadblock_connectors) {
      const std::string geom = gpkg_polygon_blob(r.polygon, srs);
      Query q = w.row();
      q.bind(int64_t(r.id)).bind_blob(geom);
      bind_id(q, r.from_roadblock);
      bind_id(q, r.to_roadblock);
      bind_id(q, r.intersection_id).run();
    }
  }
  const std::pair<const char*, const std::vector<MapArea>*> areas[] = {{"intersections", &map.intersections},
                                                                       {"crosswalks", &map.crosswalks},
                                                                       {"walkways", &map.walkways},
                                                                       {"carpark_areas", &map.carpark_areas}};
  for (const auto& [table, objects] : areas) {
    LayerWriter w(db, table, "POLYGON", "", srs);
    for (const MapArea& a : *objects) {
      const std::string geom = gpkg_polygon_blob(a.polygon, srs);
      w.row().bind(int64_t(a.id)).bind_blob(geom).run();
    }
  }
  {
    LayerWriter w(db, "stop_polygons", "POLYGON", "stop_polygon_type_fid INTEGER", srs);
    for (const StopLine& s : map.stop_lines) {
      const std::string geom = gpkg_polygon_blob(s.polygon, srs);
      w.row().bind(int64_t(s.id)).bind_blob(geom).bind(int64_t(stop_polygon_type(s.type))).run();
    }
  }
  {
    LayerWriter w(db, "boundaries", "LINESTRING", "sgdrive_boundary_type INTEGER", srs);
    for (const Boundary& b : map.boundaries) {
      const std::string geom = gpkg_line_blob(b.line.points(), srs);
      w.row().bind(int64_t(b.id)).bind_blob(geom).bind(int64_t(b.type)).run();
    }
  }
  // Layers nuPlan's drivable area reads; sgdrive's scorer builds its own (docs/reference/navsim.md §8).
  LayerWriter(db, "road_segments", "POLYGON", "", srs);
  LayerWriter(db, "generic_drivable_areas", "POLYGON", "", srs);
}

}  // namespace

std::string gpkg_polygon_blob(const Ring& ring, int srs_id) {
  std::string out = header(srs_id, 3);
  append_u32(out, 1);
  std::vector<Vec2> closed = ring;
  if (!closed.empty()) closed.push_back(closed.front());
  append_points(out, closed);
  return out;
}

std::string gpkg_line_blob(const std::vector<Vec2>& points, int srs_id) {
  std::string out = header(srs_id, 2);
  append_points(out, points);
  return out;
}

void write_nuplan_map(const Map& map, const std::string& path, int utm_epsg) {
  const std::optional<Crs> crs = crs_from_epsg(utm_epsg);
  require(crs && crs->kind == Crs::Kind::wgs84_utm, "{}: EPSG:{} is not a WGS 84 / UTM zone", path, utm_epsg);
  AtomicPath file(path);
  {
    SqliteConnection db(path, file.temp_path(), SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, "GeoPackage");
    db.exec("PRAGMA journal_mode = OFF; PRAGMA synchronous = OFF; BEGIN");
    db.exec(kCoreTables);
    Query(db, "INSERT INTO gpkg_spatial_ref_sys VALUES (?, ?, 'EPSG', ?, ?, NULL)")
        .bind(fmt::format("WGS 84 / UTM zone {}{}", crs->zone, crs->south ? 'S' : 'N'))
        .bind(int64_t(utm_epsg)).bind(int64_t(utm_epsg)).bind(utm_wkt(*crs)).run();
    db.exec("CREATE TABLE meta (fid INTEGER PRIMARY KEY AUTOINCREMENT NOT NULL, key TEXT, value TEXT);"
            "INSERT INTO gpkg_contents(table_name, data_type, identifier) VALUES ('meta', 'attributes', 'meta');");
    Query(db, "INSERT INTO meta(key, value) VALUES ('projectedCoordSystem', ?)").bind(fmt::format("EPSG:{}", utm_epsg)).run();
    Query(db, "INSERT INTO meta(key, value) VALUES ('sgdrive_map_name', ?)").bind(map.name).run();
    write_layers(db, map, utm_epsg);
    db.exec("COMMIT");
  }
  file.commit();
}

}  // namespace sgdrive
