#include "navsim/nuplan_map.h"

#include <nlohmann/json.hpp>

#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>

#include "common/config.h"
#include "common/error.h"
#include "common/log.h"
#include "geometry/geos.h"
#include "navsim/geopackage_geometry.h"
#include "navsim/map_projection.h"
#include "scene/sqlite.h"

namespace sgdrive {

const char* const kNuplanLocations[4] = {"us-nv-las-vegas-strip", "us-pa-pittsburgh-hazelwood", "us-ma-boston",
                                         "sg-one-north"};

std::string nuplan_map_file(const std::string& maps_root, const std::string& location,
                            const std::string& map_version) {
  namespace fs = std::filesystem;
  const fs::path index = fs::path(maps_root) / (map_version + ".json");
  require(fs::exists(index), "{}: no such file (the nuPlan maps root needs {}.json)", index.string(), map_version);
  const nlohmann::json versions = read_json_file(index.string());
  const auto entry = versions.find(location);
  require(entry != versions.end() && entry->is_object() && entry->contains("version") &&
              (*entry)["version"].is_string(),
          "{}: no \"{}\": {{\"version\": ...}} entry", index.string(), location);
  const fs::path file = fs::path(maps_root) / location / (*entry)["version"].get<std::string>() / "map.gpkg";
  require(fs::is_regular_file(file), "{}: no such map file (named by {})", file.string(), index.string());
  return file.string();
}

namespace {

// One GeoPackage layer (a feature table, or a plain attribute table such as `meta`) read row by
// row, with errors naming the file, the layer, the feature id and the column.
class Layer {
 public:
  Layer(SqliteConnection& db, const std::string& table, const std::vector<std::string>& columns,
        const Crs& target)
      : db_(db), table_(table), target_(target) {
    require(db.has_table(table), "{}: no layer '{}'", db.path(), table);
    std::string pk;
    std::set<std::string> present;
    {
      Query info(db, "SELECT name, pk FROM pragma_table_info(?)");
      info.bind(table);
      while (info.step()) {
        present.insert(info.text(0));
        if (info.i64(1) == 1) pk = info.text(0);
      }
    }
    require(!pk.empty(), "{}: layer '{}' has no integer primary key (feature id)", db.path(), table);
    find_geometry_column(present);
    std::string sql = "SELECT \"" + pk + "\"";
    if (!geometry_column_.empty()) sql += ", \"" + geometry_column_ + "\"";
    for (const std::string& c : columns) {
      require(present.count(c), "{}: layer '{}' has no column '{}'", db.path(), table, c);
      sql += ", \"" + c + "\"";
    }
    sql += " FROM \"" + table + "\" ORDER BY \"" + pk + "\"";
    for (size_t i = 0; i < columns.size(); ++i) column_at_[columns[i]] = int(i) + (geometry_column_.empty() ? 1 : 2);
    query_ = std::make_unique<Query>(db, sql);
  }

  bool next() { return query_->step(); }
  MapId fid() const { return query_->i64(0); }

  // An id column: an integer, or a number stored as text or real (nuPlan compares them as ints).
  MapId id(const std::string& column, bool optional = false) const {
    const int c = column_at_.at(column);
    if (query_->is_null(c)) {
      require(optional, "{}: missing {}", where(), column);
      return kNoId;
    }
    if (query_->type(c) == SQLITE_INTEGER) return query_->i64(c);
    const std::string text = query_->text(c);
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    require(!text.empty() && *end == '\0' && std::isfinite(v) && v == std::floor(v) && std::fabs(v) < 9e15,
            "{}: {} is '{}', not an id", where(), column, text);
    return MapId(v);
  }
  // A real column; NULL or NaN gives `missing` (nuPlan: a speed limit that is NaN is unknown).
  double real(const std::string& column, double missing) const {
    const int c = column_at_.at(column);
    if (query_->is_null(c)) return missing;
    const int t = query_->type(c);
    require(t == SQLITE_INTEGER || t == SQLITE_FLOAT, "{}: {} is not a number", where(), column);
    const double v = query_->f64(c);
    return std::isfinite(v) ? v : missing;
  }
  std::string text(const std::string& column) const {
    const int c = column_at_.at(column);
    return query_->is_null(c) ? std::string() : query_->text(c);
  }

  // The row's geometry, converted to the target system.
  GpkgGeometry geometry() const {
    require(!geometry_column_.empty(), "{}: layer '{}' has no geometry column", db_.path(), table_);
    require(!query_->is_null(1), "{}: no geometry", where());
    GpkgGeometry g = parse_gpkg_geometry(std::string(query_->blob(1)), where() + " geometry");
    auto to_target = [&](Vec2& p) { p = convert(p, *source_, target_); };
    for (Vec2& p : g.points) to_target(p);
    for (auto& line : g.lines)
      for (Vec2& p : line) to_target(p);
    for (GpkgPolygon& polygon : g.polygons) {
      for (Vec2& p : polygon.exterior) to_target(p);
      for (Ring& hole : polygon.holes)
        for (Vec2& p : hole) to_target(p);
    }
    return g;
  }
  Polyline line() const {
    GpkgGeometry g = geometry();
    require(g.type == GpkgGeometry::Type::line_string || (g.type == GpkgGeometry::Type::multi_line_string && g.lines.size() == 1),
            "{}: geometry is not a line string", where());
    require(g.lines[0].size() >= 2, "{}: line string with {} points", where(), g.lines[0].size());
    return Polyline(g.lines[0]);
  }
  Ring polygon() {
    GpkgGeometry g = geometry();
    require(g.type == GpkgGeometry::Type::polygon || g.type == GpkgGeometry::Type::multi_polygon,
            "{}: geometry is not a polygon", where());
    require(!g.polygons.empty(), "{}: empty polygon", where());
    size_t largest = 0;
    for (size_t i = 1; i < g.polygons.size(); ++i)
      if (std::fabs(signed_area(g.polygons[i].exterior)) > std::fabs(signed_area(g.polygons[largest].exterior)))
        largest = i;
    parts_dropped_ += g.polygons.size() - 1;
    for (const GpkgPolygon& p : g.polygons) holes_dropped_ += p.holes.size();
    Ring ring = std::move(g.polygons[largest].exterior);
    ring.pop_back();  // WKB repeats the first vertex; a Ring does not
    require(ring.size() >= 3, "{}: polygon with {} vertices", where(), ring.size());
    return ring;
  }

  std::string where() const { return fmt::format("{}: layer '{}' feature {}", db_.path(), table_, fid()); }

  ~Layer() {
    if (parts_dropped_)
      spdlog::warn("{}: layer '{}': {} smaller parts of multi-polygons dropped (map polygons are simple rings)",
                   db_.path(), table_, parts_dropped_);
    if (holes_dropped_)
      spdlog::warn("{}: layer '{}': {} polygon holes dropped (map polygons are simple rings)", db_.path(), table_,
                   holes_dropped_);
  }

 private:
  // The feature table's geometry column and its coordinate system (gpkg_geometry_columns and
  // gpkg_spatial_ref_sys, GeoPackage 1.3 §1.1.2-1.1.3).
  void find_geometry_column(const std::set<std::string>& present) {
    if (!db_.has_table("gpkg_geometry_columns")) return;
    Query q(db_,
            "SELECT g.column_name, g.srs_id, s.organization, s.organization_coordsys_id, s.definition "
            "FROM gpkg_geometry_columns g LEFT JOIN gpkg_spatial_ref_sys s ON s.srs_id = g.srs_id "
            "WHERE g.table_name = ?");
    q.bind(table_);
    if (!q.step()) return;
    geometry_column_ = q.text(0);
    require(present.count(geometry_column_), "{}: layer '{}' has no column '{}' (its geometry column)", db_.path(),
            table_, geometry_column_);
    const int64_t srs_id = q.i64(1);
    require(srs_id > 0, "{}: layer '{}' has an undefined coordinate system (srs_id {})", db_.path(), table_, srs_id);
    std::string organization = q.text(2);
    for (char& ch : organization) ch = char(std::toupper(static_cast<unsigned char>(ch)));
    source_ = organization == "EPSG" ? crs_from_epsg(int(q.i64(3))) : parse_crs(q.text(4));
    require(source_.has_value(), "{}: layer '{}' is in coordinate system {} {} ('{}'), neither WGS 84 nor WGS 84 / UTM",
            db_.path(), table_, q.text(2), q.i64(3), q.text(4).substr(0, 80));
    convert(Vec2{}, *source_, target_);  // throws now for a pair it cannot convert
  }

  SqliteConnection& db_;
  std::string table_;
  Crs target_;
  std::optional<Crs> source_;
  std::string geometry_column_;
  std::map<std::string, int> column_at_;
  std::unique_ptr<Query> query_;
  size_t parts_dropped_ = 0, holes_dropped_ = 0;
};

// meta's sgdrive_map_name, where sgdrive wrote the map (gpkg_writer.h).
std::optional<std::string> nuplan_map_name(SqliteConnection& db) {
  if (!db.has_table("meta")) return std::nullopt;
  Query q(db, "SELECT value FROM meta WHERE key = 'sgdrive_map_name'");
  if (!q.step() || q.is_null(0)) return std::nullopt;
  return q.text(0);
}

// The `meta` table's projectedCoordSystem (a key/value attribute table).
Crs map_projection(SqliteConnection& db) {
  require(db.has_table("meta"), "{}: no 'meta' table (nuPlan maps name their projection there)", db.path());
  Query q(db, "SELECT value FROM meta WHERE key = 'projectedCoordSystem'");
  require(q.step(), "{}: the 'meta' table has no projectedCoordSystem", db.path());
  const std::string text = q.text(0);
  std::optional<Crs> crs = parse_crs(text);
  require(crs && crs->kind == Crs::Kind::wgs84_utm, "{}: meta projectedCoordSystem '{}' is not a WGS 84 / UTM zone",
          db.path(), text);
  return *crs;
}

bool has_column(SqliteConnection& db, const std::string& table, const std::string& column) {
  if (!db.has_table(table)) return false;
  Query q(db, "SELECT count(*) FROM pragma_table_info(?) WHERE name = ?");
  q.bind(table).bind(column).step();
  return q.i64(0) > 0;
}

// Marks a connector whose turn is derived once its baseline is read.
constexpr TurnType kTurnFromBaseline = static_cast<TurnType>(255);

// nuPlan's StopLineType (maps_datatypes.py): 0 ped crossing, 1 stop sign, 2 traffic light,
// 3 turn stop, 4 yield, 5 unknown.
StopLineType stop_line_type(int64_t code) {
  switch (code) {
    case 0: return StopLineType::ped_crossing;
    case 1: return StopLineType::stop_sign;
    case 2: return StopLineType::traffic_light;
    case 4: return StopLineType::yield;
    default: return StopLineType::other;
  }
}

// The turn a connector's centreline makes: its heading change, end against start.
TurnType turn_of(const Polyline& baseline) {
  const double change = std::remainder(baseline.heading_at(baseline.length()) - baseline.heading_at(0), 2 * M_PI);
  constexpr double kStraight = M_PI / 6, kUTurn = 5 * M_PI / 6;
  if (std::fabs(change) < kStraight) return TurnType::straight;
  if (std::fabs(change) > kUTurn) return TurnType::u_turn;
  return change > 0 ? TurnType::left : TurnType::right;
}

// "12, 15" -> {12, 15} (lane_connectors.traffic_light_stop_line_fids).
std::vector<MapId> id_list(const std::string& text, const std::string& where) {
  std::vector<MapId> ids;
  std::string token;
  auto flush = [&] {
    if (token.empty()) return;
    char* end = nullptr;
    const long long v = std::strtoll(token.c_str(), &end, 10);
    require(*end == '\0', "{}: '{}' in the stop line list is not an id", where, token);
    ids.push_back(v);
    token.clear();
  };
  for (char ch : text) {
    if (ch == ',') flush();
    else if (ch != ' ') token += ch;
  }
  flush();
  return ids;
}

void read_baselines(SqliteConnection& db, const Crs& utm, Map& map) {
  std::map<MapId, Lane*> lanes;
  std::map<MapId, LaneConnector*> connectors;
  for (Lane& l : map.lanes) lanes[l.id] = &l;
  for (LaneConnector& c : map.lane_connectors) connectors[c.id] = &c;
  Layer layer(db, "baseline_paths", {"lane_fid", "lane_connector_fid"}, utm);
  while (layer.next()) {
    const MapId lane = layer.id("lane_fid", true), connector = layer.id("lane_connector_fid", true);
    Polyline* target = nullptr;
    if (lane != kNoId && lanes.count(lane)) target = &lanes[lane]->baseline;
    else if (connector != kNoId && connectors.count(connector)) target = &connectors[connector]->baseline;
    if (!target) continue;  // a baseline of an object the map does not hold
    require(target->empty(), "{}: a second baseline for lane {} / lane connector {}", layer.where(), lane, connector);
    *target = layer.line();
  }
}

// nuPlan builds its map objects lazily, so a reference to an object a map lacks fails only where
// it is followed, and real maps may hold a few. Here the objects that cannot work are dropped (a
// lane without its roadblock or baseline, a connector without its lanes, baseline or polygon),
// references that may be absent are cleared, and each kind is counted in one warning naming the
// file and the first ids.
class MapRepair {
 public:
  explicit MapRepair(std::string path) : path_(std::move(path)) {}
  ~MapRepair() {
    for (const auto& [what, ids] : found_)
      spdlog::warn("{}: {} {} (first: {})", path_, ids.size(), what,
                   fmt::join(std::vector<MapId>(ids.begin(), ids.begin() + std::min<size_t>(ids.size(), 3)), ", "));
  }
  void note(const std::string& what, MapId id) { found_[what].push_back(id); }

  void run(Map& map) {
    std::set<MapId> roadblocks, connectors, intersections, stop_lines, boundaries;
    for (const Roadblock& r : map.roadblocks) roadblocks.insert(r.id);
    for (const RoadblockConnector& r : map.roadblock_connectors) connectors.insert(r.id);
    for (const MapArea& a : map.intersections) intersections.insert(a.id);
    for (const StopLine& l : map.stop_lines) stop_lines.insert(l.id);
    for (const Boundary& b : map.boundaries) boundaries.insert(b.id);
    drop(map.lanes, [&](const Lane& l) {
      if (l.baseline.empty()) return note("lanes without a baseline path dropped", l.id), true;
      if (!roadblocks.count(l.roadblock_id)) return note("lanes of a missing lane group dropped", l.id), true;
      return false;
    });
    std::set<MapId> lanes;
    for (Lane& l : map.lanes) {
      lanes.insert(l.id);
      clear_missing(l.left_boundary, boundaries, "lane boundary references to missing boundaries cleared", l.id);
      clear_missing(l.right_boundary, boundaries, "lane boundary references to missing boundaries cleared", l.id);
    }
    drop(map.lane_connectors, [&](const LaneConnector& c) {
      if (c.baseline.empty()) return note("lane connectors without a baseline path dropped", c.id), true;
      if (c.polygon.empty()) return note("lane connectors without a polygon dropped", c.id), true;
      if (!lanes.count(c.exit_lane) || !lanes.count(c.entry_lane))
        return note("lane connectors to or from a missing lane dropped", c.id), true;
      return false;
    });
    for (LaneConnector& c : map.lane_connectors) {
      clear_missing(c.roadblock_connector_id, connectors, "lane connectors' missing lane group connectors cleared", c.id);
      const size_t before = c.stop_line_ids.size();
      c.stop_line_ids.erase(std::remove_if(c.stop_line_ids.begin(), c.stop_line_ids.end(),
                                           [&](MapId id) { return !stop_lines.count(id); }),
                            c.stop_line_ids.end());
      if (c.stop_line_ids.size() != before) note("lane connectors naming missing stop lines (names dropped)", c.id);
    }
    for (RoadblockConnector& r : map.roadblock_connectors) {
      clear_missing(r.from_roadblock, roadblocks, "lane group connectors' missing lane groups cleared", r.id);
      clear_missing(r.to_roadblock, roadblocks, "lane group connectors' missing lane groups cleared", r.id);
      clear_missing(r.intersection_id, intersections, "lane group connectors' missing intersections cleared", r.id);
    }
  }

 private:
  template <typename T, typename Drop>
  static void drop(std::vector<T>& objects, Drop should_drop) {
    objects.erase(std::remove_if(objects.begin(), objects.end(), should_drop), objects.end());
  }
  void clear_missing(MapId& ref, const std::set<MapId>& present, const std::string& what, MapId owner) {
    if (ref != kNoId && !present.count(ref)) {
      note(what, owner);
      ref = kNoId;
    }
  }
  std::string path_;
  std::map<std::string, std::vector<MapId>> found_;
};

// Adjacent lanes: lane_index - 1 and + 1 in the same lane group (nuPlan's Lane.adjacent_edges).
void link_neighbours(Map& map) {
  std::map<std::pair<MapId, int>, MapId> by_index;
  for (const Lane& l : map.lanes) by_index[{l.roadblock_id, l.lane_index}] = l.id;
  for (Lane& l : map.lanes) {
    auto left = by_index.find({l.roadblock_id, l.lane_index - 1});
    auto right = by_index.find({l.roadblock_id, l.lane_index + 1});
    l.left_neighbor = left == by_index.end() ? kNoId : left->second;
    l.right_neighbor = right == by_index.end() ? kNoId : right->second;
  }
}

// A connector's stop lines are those of traffic_light_stop_line_fids whose polygon its baseline
// crosses (nuPlan's NuPlanLaneConnector.stop_lines).
void keep_crossed_stop_lines(Map& map) {
  std::map<MapId, const StopLine*> stop_lines;
  for (const StopLine& s : map.stop_lines) stop_lines[s.id] = &s;
  for (LaneConnector& c : map.lane_connectors) {
    if (c.stop_line_ids.empty()) continue;
    const Geometry baseline = Geometry::linestring(c.baseline.points());
    std::vector<MapId> crossed;
    for (MapId id : c.stop_line_ids) {
      if (Geometry::polygon(stop_lines.at(id)->polygon).intersects(baseline)) crossed.push_back(id);
    }
    c.stop_line_ids = std::move(crossed);
  }
}

}  // namespace

std::string nuplan_map_name(const std::string& gpkg_path, const std::string& location) {
  require(std::filesystem::is_regular_file(gpkg_path), "{}: no such map file", gpkg_path);
  SqliteConnection db(gpkg_path, gpkg_path, SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX, "GeoPackage");
  return nuplan_map_name(db).value_or(location);
}

std::unique_ptr<Map> read_nuplan_map(const std::string& gpkg_path, const std::string& location) {
  require(std::filesystem::is_regular_file(gpkg_path), "{}: no such map file", gpkg_path);
  SqliteConnection db(gpkg_path, gpkg_path, SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX, "GeoPackage");
  const Crs utm = map_projection(db);
  auto map = std::make_unique<Map>();
  // A map sgdrive wrote (gpkg_writer.h) carries its name and sgdrive's own columns, read as stored.
  const std::optional<std::string> own_name = nuplan_map_name(db);
  const bool written_by_sgdrive = own_name.has_value();
  map->name = own_name.value_or(location);

  {
    Layer layer(db, "lanes_polygons",
                {"lane_fid", "lane_group_fid", "lane_index", "left_boundary_fid", "right_boundary_fid", "speed_limit_mps"},
                utm);
    while (layer.next()) {
      Lane l;
      l.id = layer.fid();
      require(layer.id("lane_fid") == l.id, "{}: lane_fid {} differs from the feature id", layer.where(),
              layer.id("lane_fid"));
      l.roadblock_id = layer.id("lane_group_fid");
      l.lane_index = int(layer.id("lane_index"));
      l.left_boundary = layer.id("left_boundary_fid", true);
      l.right_boundary = layer.id("right_boundary_fid", true);
      l.speed_limit_mps = layer.real("speed_limit_mps", 0);
      l.polygon = layer.polygon();
      map->lanes.push_back(std::move(l));
    }
  }
  {
    std::vector<std::string> columns = {"exit_lane_fid", "entry_lane_fid", "lane_group_connector_fid",
                                        "speed_limit_mps", "traffic_light_stop_line_fids"};
    if (written_by_sgdrive) columns.insert(columns.end(), {"sgdrive_turn_type", "sgdrive_stop_line_fids"});
    Layer layer(db, "lane_connectors", columns, utm);
    while (layer.next()) {
      LaneConnector c;
      c.id = layer.fid();
      c.exit_lane = layer.id("exit_lane_fid");
      c.entry_lane = layer.id("entry_lane_fid");
      c.roadblock_connector_id = layer.id("lane_group_connector_fid", true);
      c.speed_limit_mps = layer.real("speed_limit_mps", 0);
      const std::string stop_lines = layer.text("traffic_light_stop_line_fids");
      c.has_traffic_light = !stop_lines.empty();  // nuPlan: bool() of the raw string
      c.stop_line_ids = id_list(written_by_sgdrive ? layer.text("sgdrive_stop_line_fids") : stop_lines, layer.where());
      const MapId turn = written_by_sgdrive ? layer.id("sgdrive_turn_type", true) : kNoId;
      c.turn = turn >= 0 && turn <= int(TurnType::u_turn) ? static_cast<TurnType>(turn) : kTurnFromBaseline;
      map->lane_connectors.push_back(std::move(c));
    }
  }
  {
    std::map<MapId, LaneConnector*> connectors;
    for (LaneConnector& c : map->lane_connectors) connectors[c.id] = &c;
    Layer layer(db, "gen_lane_connectors_scaled_width_polygons", {"lane_connector_fid"}, utm);
    while (layer.next()) {
      auto it = connectors.find(layer.id("lane_connector_fid"));
      if (it == connectors.end()) continue;
      require(it->second->polygon.empty(), "{}: a second polygon for lane connector {}", layer.where(), it->first);
      it->second->polygon = layer.polygon();
    }
  }
  read_baselines(db, utm, *map);
  {
    Layer layer(db, "lane_groups_polygons", {}, utm);
    while (layer.next()) map->roadblocks.push_back({layer.fid(), layer.polygon(), {}, {}, {}});
  }
  {
    Layer layer(db, "lane_group_connectors", {"from_lane_group_fid", "to_lane_group_fid", "intersection_fid"}, utm);
    while (layer.next()) {
      RoadblockConnector r;
      r.id = layer.fid();
      r.from_roadblock = layer.id("from_lane_group_fid", true);
      r.to_roadblock = layer.id("to_lane_group_fid", true);
      r.intersection_id = layer.id("intersection_fid", true);
      r.polygon = layer.polygon();
      map->roadblock_connectors.push_back(std::move(r));
    }
  }
  const std::pair<const char*, std::vector<MapArea>*> areas[] = {{"intersections", &map->intersections},
                                                                 {"crosswalks", &map->crosswalks},
                                                                 {"walkways", &map->walkways},
                                                                 {"carpark_areas", &map->carpark_areas}};
  for (const auto& [table, target] : areas) {
    Layer layer(db, table, {}, utm);
    while (layer.next()) target->push_back({layer.fid(), layer.polygon()});
  }
  {
    Layer layer(db, "stop_polygons", {"stop_polygon_type_fid"}, utm);
    while (layer.next())
      map->stop_lines.push_back({layer.fid(), stop_line_type(layer.id("stop_polygon_type_fid", true)), layer.polygon()});
  }
  {
    // Painted-line types: only where sgdrive wrote them (its camera renderer draws them).
    Layer layer(db, "boundaries",
                written_by_sgdrive ? std::vector<std::string>{"sgdrive_boundary_type"} : std::vector<std::string>{}, utm);
    while (layer.next()) {
      Boundary b;
      b.id = layer.fid();
      const MapId type = written_by_sgdrive ? layer.id("sgdrive_boundary_type", true) : kNoId;
      if (type >= 0 && type <= int(BoundaryType::center_double)) b.type = static_cast<BoundaryType>(type);
      b.line = layer.line();
      map->boundaries.push_back(std::move(b));
    }
  }
  MapRepair(gpkg_path).run(*map);
  for (LaneConnector& c : map->lane_connectors)
    if (c.turn == kTurnFromBaseline) c.turn = turn_of(c.baseline);
  if (!written_by_sgdrive) keep_crossed_stop_lines(*map);
  link_neighbours(*map);
  try {
    map->finalize();
  } catch (const Error& e) {
    fail("{}: {}", gpkg_path, e.what());
  }
  return map;
}

}  // namespace sgdrive
