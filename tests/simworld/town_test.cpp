// The procedural town (docs/reference/simworld.md §1) checked with geometry directly, over many seeds: lanes and
// connectors fit their polygons and each other, the drivable area of docs/reference/navsim.md §4 covers them,
// neighbours are where they claim to be, the lane graph has no dead ends, furniture stays off
// the lanes, and the config reader is strict.
#include "simworld/town.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "common/rng.h"
#include "geometry/geos.h"

namespace sgdrive {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr int kSeeds = 20;

const std::vector<std::shared_ptr<Map>>& default_towns() {
  static const std::vector<std::shared_ptr<Map>> towns = [] {
    std::vector<std::shared_ptr<Map>> maps;
    for (int s = 0; s < kSeeds; ++s) maps.push_back(generate_town(TownConfig{}, 1000 + s, "town-" + std::to_string(s)));
    return maps;
  }();
  return towns;
}

double segment_heading(Vec2 a, Vec2 b) { return std::atan2(b.y - a.y, b.x - a.x); }
double start_heading(const Polyline& line) { return segment_heading(line.points()[0], line.points()[1]); }
double end_heading(const Polyline& line) {
  const auto& p = line.points();
  return segment_heading(p[p.size() - 2], p.back());
}

// Every vertex moved `d` towards the interior along the bisector of its edges' inward normals.
std::vector<Vec2> pulled_inward(const Ring& ring, double d) {
  const double side = signed_area(ring) > 0 ? 1.0 : -1.0;  // interior on the left of CCW edges
  const size_t n = ring.size();
  std::vector<Vec2> out;
  for (size_t i = 0; i < n; ++i) {
    Vec2 normal;
    for (size_t step = 1; step < n && normal.norm() == 0; ++step)  // skip repeated vertices
      normal = (ring[i] - ring[(i + n - step) % n]).normalized().perp() * side;
    Vec2 next_normal;
    for (size_t step = 1; step < n && next_normal.norm() == 0; ++step)
      next_normal = (ring[(i + step) % n] - ring[i]).normalized().perp() * side;
    out.push_back(ring[i] + (normal + next_normal).normalized() * d);
  }
  return out;
}

// Points inside the ring, drawn uniformly from its bounding box.
std::vector<Vec2> interior_samples(const Ring& ring, int count, Rng& rng) {
  Bounds b = bounds_of(ring);
  std::vector<Vec2> out;
  for (int tries = 0; tries < 50 * count && int(out.size()) < count; ++tries) {
    Vec2 p{rng.uniform(b.min_x, b.max_x), rng.uniform(b.min_y, b.max_y)};
    if (point_in_ring(ring, p)) out.push_back(p);
  }
  return out;
}

struct Region {
  const Ring* ring;
  Bounds bounds;
};

// docs/reference/navsim.md §4: a point is drivable when a roadblock, intersection or car park contains it.
struct DrivableArea {
  std::vector<Region> regions;
  explicit DrivableArea(const Map& map) {
    for (const auto& r : map.roadblocks) regions.push_back({&r.polygon, bounds_of(r.polygon)});
    for (const auto& a : map.intersections) regions.push_back({&a.polygon, bounds_of(a.polygon)});
    for (const auto& a : map.carpark_areas) regions.push_back({&a.polygon, bounds_of(a.polygon)});
  }
  bool contains(Vec2 p) const {
    for (const Region& r : regions)
      if (r.bounds.contains(p) && point_in_ring(*r.ring, p)) return true;
    return false;
  }
};

double overlap_area(const Ring& a, const Ring& b) {
  if (!bounds_of(a).intersects(bounds_of(b))) return 0;
  return Geometry::polygon(a).intersection(Geometry::polygon(b)).area();
}

// Every coordinate and attribute of a map, for equality checks.
struct Fingerprint {
  std::vector<Vec2> points;
  std::vector<double> values;
  void add(const std::vector<Vec2>& ps) {
    points.insert(points.end(), ps.begin(), ps.end());
    values.push_back(double(ps.size()));
  }
};

Fingerprint fingerprint(const Map& map) {
  Fingerprint f;
  for (const Lane& l : map.lanes) {
    f.add(l.baseline.points()), f.add(l.polygon);
    f.values.insert(f.values.end(), {double(l.id), double(l.roadblock_id), double(l.lane_index), l.speed_limit_mps,
                                     double(l.left_neighbor), double(l.right_neighbor), double(l.left_boundary),
                                     double(l.right_boundary)});
  }
  for (const LaneConnector& c : map.lane_connectors) {
    f.add(c.baseline.points()), f.add(c.polygon);
    f.values.insert(f.values.end(), {double(c.id), double(c.exit_lane), double(c.entry_lane), c.speed_limit_mps,
                                     double(c.turn), double(c.has_traffic_light), double(c.roadblock_connector_id)});
    for (MapId s : c.stop_line_ids) f.values.push_back(double(s));
  }
  for (const Roadblock& r : map.roadblocks) f.add(r.polygon), f.values.push_back(double(r.id));
  for (const RoadblockConnector& r : map.roadblock_connectors) {
    f.add(r.polygon);
    f.values.insert(f.values.end(), {double(r.id), double(r.from_roadblock), double(r.to_roadblock),
                                     double(r.intersection_id)});
  }
  for (const auto* layer : {&map.intersections, &map.crosswalks, &map.walkways, &map.carpark_areas})
    for (const MapArea& a : *layer) f.add(a.polygon), f.values.push_back(double(a.id));
  for (const StopLine& s : map.stop_lines) f.add(s.polygon), f.values.push_back(double(s.type));
  for (const Boundary& b : map.boundaries) f.add(b.line.points()), f.values.push_back(double(b.type));
  return f;
}

TEST(TownConfig, ReadsEveryFieldByName) {
  ConfigReader reader(nlohmann::json{{"grid_columns", 5}, {"lane_width_max", 3.6}, {"origin", {660000.5, 4000000.0}}},
                      "town.json");
  TownConfig config;
  read_config(reader, config);
  EXPECT_EQ(config.grid_columns, 5);
  EXPECT_EQ(config.grid_rows, 4);  // default kept
  EXPECT_DOUBLE_EQ(config.lane_width_max, 3.6);
  EXPECT_DOUBLE_EQ(config.origin.x, 660000.5);
  EXPECT_DOUBLE_EQ(config.origin.y, 4000000.0);
}

void expect_config_error(const nlohmann::json& json, const std::string& key) {
  ConfigReader reader(json, "town.json");
  TownConfig config;
  try {
    read_config(reader, config);
    ADD_FAILURE() << "no error for " << json.dump();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("town.json"), std::string::npos) << e.what();
  }
}

TEST(TownConfig, RejectsUnknownKeysAndBadValues) {
  expect_config_error({{"grid_columns", 4}, {"lane_count", 2}}, "lane_count");
  expect_config_error({{"lane_width_min", 9.0}}, "lane_width_min");
  expect_config_error({{"grid_rows", 40}}, "grid_rows");
  expect_config_error({{"lanes_min", 3}, {"lanes_max", 2}}, "lanes_min");
  expect_config_error({{"origin", {1.0}}}, "origin");
  expect_config_error({{"carparks", "three"}}, "carparks");
  expect_config_error({{"grid_columns", 2}, {"grid_rows", 2}}, "grid_columns");
  expect_config_error({{"crosswalk_width", 8.0}, {"road_length_min", 30.0}}, "road_length_min");
}

TEST(Town, SameSeedSameMapOtherSeedOtherMap) {
  TownConfig config;
  Fingerprint a = fingerprint(*generate_town(config, 7, "a"));
  Fingerprint b = fingerprint(*generate_town(config, 7, "b"));
  Fingerprint c = fingerprint(*generate_town(config, 8, "c"));
  ASSERT_EQ(a.points.size(), b.points.size());
  for (size_t i = 0; i < a.points.size(); ++i) ASSERT_TRUE(a.points[i] == b.points[i]) << i;
  EXPECT_EQ(a.values, b.values);
  EXPECT_TRUE(a.points.size() != c.points.size() || a.values != c.values ||
              !std::equal(a.points.begin(), a.points.end(), c.points.begin()));
}

TEST(Town, OriginShiftsTheWholeTown) {
  TownConfig config;
  Fingerprint local = fingerprint(*generate_town(config, 11, "local"));
  config.origin = {660000.0, 4000000.0};
  auto shifted_map = generate_town(config, 11, "utm");
  Fingerprint shifted = fingerprint(*shifted_map);
  ASSERT_EQ(local.points.size(), shifted.points.size());
  EXPECT_EQ(local.values.size(), shifted.values.size());
  double worst = 0;
  for (size_t i = 0; i < local.points.size(); ++i)
    worst = std::max(worst, distance(local.points[i] + config.origin, shifted.points[i]));
  EXPECT_LT(worst, 1e-6);
  Bounds b = shifted_map->bounds();
  EXPECT_GT(b.min_x, 659900.0);
  EXPECT_GT(b.min_y, 3999900.0);
}

TEST(Town, BaselinesLieInsideTheirPolygons) {
  for (const auto& map : default_towns()) {
    auto check = [&](const char* what, MapId id, const Polyline& baseline, const Ring& polygon) {
      ASSERT_GE(baseline.size(), 2u) << what << " " << id;
      for (double s = 0.05; s < baseline.length() - 0.05; s += 0.5) {
        Vec2 p = baseline.point_at(s);
        ASSERT_TRUE(point_in_ring(polygon, p) || distance_to_ring_boundary(polygon, p) < 0.03)
            << map->name << " " << what << " " << id << " at s=" << s;
      }
    };
    for (const Lane& l : map->lanes) check("lane", l.id, l.baseline, l.polygon);
    for (const LaneConnector& c : map->lane_connectors) check("connector", c.id, c.baseline, c.polygon);
  }
}

TEST(Town, ConnectorsJoinTheirLanesSmoothly) {
  for (const auto& map : default_towns()) {
    double worst_heading = 0;
    for (const LaneConnector& c : map->lane_connectors) {
      const Lane* exit = map->lane(c.exit_lane);
      const Lane* entry = map->lane(c.entry_lane);
      ASSERT_TRUE(exit && entry) << c.id;
      EXPECT_LE(distance(c.baseline.front(), exit->baseline.back()), 0.01) << map->name << " connector " << c.id;
      EXPECT_LE(distance(c.baseline.back(), entry->baseline.front()), 0.01) << map->name << " connector " << c.id;
      double start_error = std::abs(wrap_angle(start_heading(c.baseline) - end_heading(exit->baseline)));
      double end_error = std::abs(wrap_angle(end_heading(c.baseline) - start_heading(entry->baseline)));
      EXPECT_LE(start_error, 2 * kDeg) << map->name << " connector " << c.id;
      EXPECT_LE(end_error, 2 * kDeg) << map->name << " connector " << c.id;
      worst_heading = std::max({worst_heading, start_error, end_error});
      // The turn type says where the connector goes.
      double turn = wrap_angle(start_heading(entry->baseline) - end_heading(exit->baseline));
      if (c.turn == TurnType::straight) {
        EXPECT_LT(std::abs(turn), 45 * kDeg) << c.id;
      } else if (c.turn == TurnType::left) {
        EXPECT_GT(turn, 45 * kDeg) << c.id;
      } else {
        EXPECT_LT(turn, -45 * kDeg) << c.id;
      }
      EXPECT_NE(c.turn, TurnType::u_turn);
      // A connector never leaves and enters the same road direction.
      EXPECT_NE(exit->roadblock_id, entry->roadblock_id) << c.id;
    }
    EXPECT_GT(worst_heading, 0.0);  // the measurement is live
  }
}

TEST(Town, DrivableAreaCoversEveryLaneAndConnector) {
  Rng rng(5);
  for (const auto& map : default_towns()) {
    DrivableArea drivable(*map);
    auto check = [&](const char* what, MapId id, const Ring& polygon) {
      std::vector<Vec2> points = pulled_inward(polygon, 0.05);
      std::vector<Vec2> inside = interior_samples(polygon, 30, rng);
      ASSERT_EQ(inside.size(), 30u) << what << " " << id;
      points.insert(points.end(), inside.begin(), inside.end());
      for (Vec2 p : points)
        ASSERT_TRUE(drivable.contains(p)) << map->name << " " << what << " " << id << " at (" << p.x << ", " << p.y << ")";
    };
    for (const Lane& l : map->lanes) check("lane", l.id, l.polygon);
    for (const LaneConnector& c : map->lane_connectors) check("connector", c.id, c.polygon);
  }
}

TEST(Town, PolygonsAreValidAndCounterClockwise) {
  for (const auto& map : default_towns()) {
    std::vector<std::pair<std::string, const Ring*>> rings;
    for (const auto& x : map->lanes) rings.emplace_back("lane " + std::to_string(x.id), &x.polygon);
    for (const auto& x : map->lane_connectors) rings.emplace_back("connector " + std::to_string(x.id), &x.polygon);
    for (const auto& x : map->roadblocks) rings.emplace_back("roadblock " + std::to_string(x.id), &x.polygon);
    for (const auto& x : map->roadblock_connectors) rings.emplace_back("rb connector " + std::to_string(x.id), &x.polygon);
    for (const auto* layer : {&map->intersections, &map->crosswalks, &map->walkways, &map->carpark_areas})
      for (const auto& x : *layer) rings.emplace_back("area " + std::to_string(x.id), &x.polygon);
    for (const auto& x : map->stop_lines) rings.emplace_back("stop line " + std::to_string(x.id), &x.polygon);
    for (const auto& [what, ring] : rings) {
      Geometry g = Geometry::polygon(*ring);
      EXPECT_TRUE(g.is_valid()) << map->name << " " << what << ": " << g.invalid_reason();
      EXPECT_GT(signed_area(*ring), 0.0) << map->name << " " << what;
    }
  }
}

TEST(Town, LaneNeighboursAreMutualAndBesideEachOther) {
  for (const auto& map : default_towns()) {
    for (const Roadblock& rb : map->roadblocks) {
      ASSERT_FALSE(rb.lane_ids.empty());
      for (size_t k = 0; k < rb.lane_ids.size(); ++k) {
        const Lane& lane = *map->lane(rb.lane_ids[k]);
        EXPECT_EQ(lane.lane_index, int(k));
        EXPECT_EQ(lane.left_neighbor, k > 0 ? rb.lane_ids[k - 1] : kNoId);
        EXPECT_EQ(lane.right_neighbor, k + 1 < rb.lane_ids.size() ? rb.lane_ids[k + 1] : kNoId);
      }
    }
    for (const Lane& lane : map->lanes) {
      Vec2 middle = lane.baseline.point_at(lane.baseline.length() / 2);
      double width = 2 * distance_to_ring_boundary(lane.polygon, middle);
      EXPECT_GE(width, 3.2 - 0.02) << lane.id;
      EXPECT_LE(width, 3.8 + 0.02) << lane.id;
      if (lane.left_neighbor != kNoId) {
        const Lane& left = *map->lane(lane.left_neighbor);
        EXPECT_EQ(left.right_neighbor, lane.id);
        EXPECT_EQ(left.roadblock_id, lane.roadblock_id);
        PolylineProjection q = lane.baseline.project(left.baseline.point_at(left.baseline.length() / 2));
        EXPECT_GT(q.lateral, 0) << "left neighbour of lane " << lane.id << " is not on its left";
        EXPECT_NEAR(q.distance, width, 0.05) << lane.id;
      }
      // Boundaries: the left one half a lane to the left, the right one half a lane to the right.
      for (auto [id, sign] : {std::pair{lane.left_boundary, 1.0}, std::pair{lane.right_boundary, -1.0}}) {
        const Boundary* boundary = map->boundary(id);
        ASSERT_NE(boundary, nullptr) << lane.id;
        PolylineProjection q = lane.baseline.project(boundary->line.project(middle).point);
        EXPECT_NEAR(q.lateral, sign * width / 2, 0.05) << "lane " << lane.id << " boundary " << id;
      }
    }
  }
}

TEST(Town, LaneGraphIsStronglyConnected) {
  for (const auto& map : default_towns()) {
    std::map<MapId, size_t> slot;
    for (size_t i = 0; i < map->lanes.size(); ++i) slot[map->lanes[i].id] = i;
    std::vector<std::vector<size_t>> next(map->lanes.size()), previous(map->lanes.size());
    for (const Lane& lane : map->lanes) {
      EXPECT_FALSE(lane.successors.empty()) << map->name << " lane " << lane.id << " is a dead end";
      for (MapId c : lane.successors) {
        size_t to = slot.at(map->lane_connector(c)->entry_lane);
        next[slot.at(lane.id)].push_back(to);
        previous[to].push_back(slot.at(lane.id));
      }
    }
    for (const auto* graph : {&next, &previous}) {
      std::vector<bool> seen(map->lanes.size(), false);
      std::vector<size_t> stack{0};
      seen[0] = true;
      while (!stack.empty()) {
        size_t v = stack.back();
        stack.pop_back();
        for (size_t w : (*graph)[v])
          if (!seen[w]) seen[w] = true, stack.push_back(w);
      }
      EXPECT_EQ(std::count(seen.begin(), seen.end(), true), long(map->lanes.size())) << map->name;
    }
  }
}

TEST(Town, IdsAreUniqueAcrossLayers) {
  for (const auto& map : default_towns()) {
    std::vector<MapId> ids;
    for (const auto& x : map->lanes) ids.push_back(x.id);
    for (const auto& x : map->lane_connectors) ids.push_back(x.id);
    for (const auto& x : map->roadblocks) ids.push_back(x.id);
    for (const auto& x : map->roadblock_connectors) ids.push_back(x.id);
    for (const auto* layer : {&map->intersections, &map->crosswalks, &map->walkways, &map->carpark_areas})
      for (const auto& x : *layer) ids.push_back(x.id);
    for (const auto& x : map->stop_lines) ids.push_back(x.id);
    for (const auto& x : map->boundaries) ids.push_back(x.id);
    std::set<MapId> unique(ids.begin(), ids.end());
    EXPECT_EQ(unique.size(), ids.size()) << map->name;
    EXPECT_EQ(unique.count(kNoId), 0u);
  }
}

TEST(Town, WalkwaysCrosswalksAndCarparksKeepTheirPlace) {
  constexpr double kTolerance = 0.01;  // m²
  for (const auto& map : default_towns()) {
    for (const MapArea& walkway : map->walkways) {
      for (const Roadblock& rb : map->roadblocks) ASSERT_LT(overlap_area(walkway.polygon, rb.polygon), kTolerance);
      for (const MapArea& x : map->intersections) ASSERT_LT(overlap_area(walkway.polygon, x.polygon), kTolerance);
      for (const LaneConnector& c : map->lane_connectors) ASSERT_LT(overlap_area(walkway.polygon, c.polygon), kTolerance);
      for (const MapArea& x : map->carpark_areas) ASSERT_LT(overlap_area(walkway.polygon, x.polygon), kTolerance);
    }
    for (const MapArea& crosswalk : map->crosswalks) {
      double on_lanes = 0;
      for (const Lane& l : map->lanes) on_lanes += overlap_area(crosswalk.polygon, l.polygon);
      // It spans the road: its whole area lies on lanes of that road.
      EXPECT_NEAR(on_lanes, Geometry::polygon(crosswalk.polygon).area(), 0.05) << map->name << " crosswalk " << crosswalk.id;
      for (const MapArea& x : map->intersections) ASSERT_LT(overlap_area(crosswalk.polygon, x.polygon), kTolerance);
      for (const LaneConnector& c : map->lane_connectors) ASSERT_LT(overlap_area(crosswalk.polygon, c.polygon), kTolerance);
    }
    for (const MapArea& carpark : map->carpark_areas) {
      std::set<MapId> touched;
      for (const Roadblock& rb : map->roadblocks)
        if (overlap_area(carpark.polygon, rb.polygon) > kTolerance) touched.insert(rb.id);
      // It adjoins one road: its edge overlaps the outermost lanes of one roadblock.
      EXPECT_EQ(touched.size(), 1u) << map->name << " car park " << carpark.id;
      for (const MapArea& x : map->intersections) ASSERT_LT(overlap_area(carpark.polygon, x.polygon), kTolerance);
    }
  }
}

TEST(Town, StopLinesAndTrafficLightsSitOnTheirApproach) {
  for (const auto& map : default_towns()) {
    std::map<MapId, const StopLine*> stop_lines;
    for (const StopLine& s : map->stop_lines) stop_lines[s.id] = &s;
    for (const LaneConnector& c : map->lane_connectors) {
      if (c.has_traffic_light) {
        ASSERT_EQ(c.stop_line_ids.size(), 1u) << map->name << " connector " << c.id;
      }
      for (MapId id : c.stop_line_ids) {
        const StopLine& s = *stop_lines.at(id);
        EXPECT_EQ(s.type == StopLineType::traffic_light, c.has_traffic_light) << c.id;
        const Lane& exit = *map->lane(c.exit_lane);
        // Across the exit lane, within a crosswalk plus a metre of its end.
        Vec2 centre{0, 0};
        for (Vec2 p : s.polygon) centre += p / double(s.polygon.size());
        EXPECT_TRUE(point_in_ring(exit.polygon, centre)) << "stop line " << id;
        PolylineProjection q = exit.baseline.project(centre);
        EXPECT_LT(exit.baseline.length() - q.s, TownConfig{}.crosswalk_width + 1.01) << "stop line " << id;
        EXPECT_NEAR(q.lateral, 0, 0.01);
      }
    }
  }
}

TEST(Town, HasTheVarietyOfATown) {
  std::set<size_t> lanes_per_roadblock;
  std::set<TurnType> turns;
  std::set<StopLineType> stop_types;
  size_t one_way = 0, signalised = 0, unsignalised = 0, curved = 0, approaches_without_straight = 0;
  double fastest_turn = 0, min_width = 1e9, max_width = 0;
  for (const auto& map : default_towns()) {
    EXPECT_GE(map->intersections.size(), 9u);
    EXPECT_GT(map->crosswalks.size(), 0u);
    EXPECT_GT(map->walkways.size(), 0u);
    EXPECT_GT(map->carpark_areas.size(), 0u);
    EXPECT_GT(map->stop_lines.size(), 0u);
    for (const Roadblock& rb : map->roadblocks) {
      lanes_per_roadblock.insert(rb.lane_ids.size());
      const Lane& left = *map->lane(rb.lane_ids.front());
      one_way += map->boundary(left.left_boundary)->type == BoundaryType::road_edge;
      // Curved: the middle of the lane is well off the chord between its ends.
      const Polyline& b = left.baseline;
      Vec2 chord = (b.back() - b.front()).normalized();
      curved += std::abs(cross(chord, b.point_at(b.length() / 2) - b.front())) > 3.0;
      for (MapId id : rb.lane_ids) {
        const Lane& l = *map->lane(id);
        EXPECT_GE(l.speed_limit_mps, 1.0);
        EXPECT_LE(l.speed_limit_mps, 17.0);
      }
      std::set<TurnType> movements;
      for (MapId rbc : rb.successors)
        for (MapId c : map->roadblock_connector(rbc)->lane_connector_ids) movements.insert(map->lane_connector(c)->turn);
      approaches_without_straight += !movements.count(TurnType::straight);
    }
    for (const LaneConnector& c : map->lane_connectors) {
      turns.insert(c.turn);
      (c.has_traffic_light ? signalised : unsignalised)++;
      if (c.turn != TurnType::straight) fastest_turn = std::max(fastest_turn, c.speed_limit_mps);
      EXPECT_LE(c.speed_limit_mps, std::min(map->lane(c.exit_lane)->speed_limit_mps, map->lane(c.entry_lane)->speed_limit_mps));
    }
    for (const StopLine& s : map->stop_lines) stop_types.insert(s.type);
    for (const Lane& l : map->lanes) {
      Vec2 middle = l.baseline.point_at(l.baseline.length() / 2);
      double width = 2 * distance_to_ring_boundary(l.polygon, middle);
      min_width = std::min(min_width, width), max_width = std::max(max_width, width);
    }
  }
  EXPECT_EQ(lanes_per_roadblock, (std::set<size_t>{1, 2, 3}));
  EXPECT_EQ(turns, (std::set<TurnType>{TurnType::straight, TurnType::left, TurnType::right}));
  EXPECT_EQ(stop_types, (std::set<StopLineType>{StopLineType::traffic_light, StopLineType::stop_sign, StopLineType::yield}));
  EXPECT_GT(one_way, 0u);
  EXPECT_GT(signalised, 0u);
  EXPECT_GT(unsignalised, 0u);
  EXPECT_GT(curved, 0u);
  EXPECT_GT(approaches_without_straight, 0u);  // T junctions and bends
  EXPECT_LT(fastest_turn, 8.0);                // turns are slower than any road
  EXPECT_LT(max_width - min_width, 0.6 + 0.05);
  EXPECT_GT(max_width - min_width, 0.2);
}

}  // namespace
}  // namespace sgdrive
