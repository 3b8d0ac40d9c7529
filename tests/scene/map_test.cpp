#include "scene/map.h"

#include <gtest/gtest.h>

#include <thread>

#include "common/error.h"

namespace sgdrive {
namespace {

Ring box(double x0, double y0, double x1, double y1) { return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}; }

using Ids = std::vector<MapId>;

// Eastbound road along y in [0, 4]:
//   roadblock 10, x in [0, 10]: lane 1 (index 0, y in [2, 4]) and lane 3 (index 1, y in [0, 2])
//   roadblock connector 30, x in [10, 20], with lane connector 5 from lane 1 to lane 2
//   roadblock 20, x in [20, 30]: lane 2
//   intersection 40 = [10, 20] x [-5, 9], crosswalk 50 = [12, 14] x [-5, 9]
// Lane 3 comes first in the vector so that sorted results differ from vector order.
void fill_tiny_map(Map& map) {
  map.name = "tiny";
  Lane lane3;
  lane3.id = 3;
  lane3.roadblock_id = 10;
  lane3.lane_index = 1;
  lane3.left_neighbor = 1;
  lane3.polygon = box(0, 0, 10, 2);
  lane3.baseline = Polyline({{0, 1}, {10, 1}});
  Lane lane1;
  lane1.id = 1;
  lane1.roadblock_id = 10;
  lane1.lane_index = 0;
  lane1.right_neighbor = 3;
  lane1.polygon = box(0, 2, 10, 4);
  lane1.baseline = Polyline({{0, 3}, {10, 3}});
  Lane lane2;
  lane2.id = 2;
  lane2.roadblock_id = 20;
  lane2.polygon = box(20, 0, 30, 4);
  lane2.baseline = Polyline({{20, 2}, {30, 2}});
  map.lanes = {lane3, lane1, lane2};

  LaneConnector connector;
  connector.id = 5;
  connector.roadblock_connector_id = 30;
  connector.exit_lane = 1;
  connector.entry_lane = 2;
  connector.polygon = box(10, 0, 20, 4);
  connector.baseline = Polyline({{10, 3}, {20, 2}});
  map.lane_connectors = {connector};

  Roadblock west, east;
  west.id = 10;
  west.polygon = box(0, 0, 10, 4);
  east.id = 20;
  east.polygon = box(20, 0, 30, 4);
  map.roadblocks = {west, east};

  RoadblockConnector junction;
  junction.id = 30;
  junction.polygon = box(10, 0, 20, 4);
  junction.from_roadblock = 10;
  junction.to_roadblock = 20;
  junction.intersection_id = 40;
  map.roadblock_connectors = {junction};

  map.intersections = {MapArea{40, box(10, -5, 20, 9)}};
  map.crosswalks = {MapArea{50, box(12, -5, 14, 9)}};
}

std::string finalize_error(Map& map) {
  try {
    map.finalize();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Map, FinalizeDerivesTheGraph) {
  Map map;
  fill_tiny_map(map);
  map.lanes[1].successors = {77};  // stale links are replaced
  map.finalize();
  ASSERT_NE(map.lane(1), nullptr);
  EXPECT_EQ(map.lane(1)->successors, Ids{5});
  EXPECT_TRUE(map.lane(1)->predecessors.empty());
  EXPECT_EQ(map.lane(2)->predecessors, Ids{5});
  EXPECT_TRUE(map.lane(2)->successors.empty());
  EXPECT_TRUE(map.lane(3)->successors.empty());
  EXPECT_EQ(map.roadblock(10)->successors, Ids{30});
  EXPECT_TRUE(map.roadblock(10)->predecessors.empty());
  EXPECT_EQ(map.roadblock(20)->predecessors, Ids{30});
  EXPECT_EQ(map.roadblock(10)->lane_ids, (Ids{1, 3}));  // by lane_index, not vector order
  EXPECT_EQ(map.roadblock(20)->lane_ids, Ids{2});
  EXPECT_EQ(map.roadblock_connector(30)->lane_connector_ids, Ids{5});
  EXPECT_EQ(map.lane_connector(5)->entry_lane, 2);
}

TEST(Map, Lookups) {
  Map map;
  fill_tiny_map(map);
  EXPECT_EQ(map.lane(1), nullptr);  // before finalize nothing is indexed
  map.finalize();
  EXPECT_EQ(map.lane(99), nullptr);
  EXPECT_EQ(map.lane_connector(1), nullptr);
  EXPECT_EQ(map.roadblock(30), nullptr);
  EXPECT_EQ(map.boundary(1), nullptr);
  EXPECT_EQ(map.lane(3)->lane_index, 1);
  EXPECT_EQ(map.polygon(MapLayer::crosswalk, 50)[0].x, 12);
  EXPECT_EQ(map.polygon(MapLayer::lane, 2)[0].x, 20);
  EXPECT_THROW(map.polygon(MapLayer::crosswalk, 40), Error);
  EXPECT_EQ(map.size(MapLayer::lane), 3u);
  EXPECT_EQ(map.size(MapLayer::intersection), 1u);
  EXPECT_EQ(map.size(MapLayer::walkway), 0u);
  Bounds b = map.bounds();
  EXPECT_EQ(b.min_x, 0);
  EXPECT_EQ(b.max_x, 30);
  EXPECT_EQ(b.min_y, -5);
  EXPECT_EQ(b.max_y, 9);
  EXPECT_STREQ(to_string(MapLayer::roadblock_connector), "roadblock_connector");
}

TEST(Map, DanglingReferencesThrow) {
  {
    Map map;
    fill_tiny_map(map);
    map.lane_connectors[0].entry_lane = 99;
    std::string error = finalize_error(map);
    EXPECT_NE(error.find("tiny"), std::string::npos) << error;
    EXPECT_NE(error.find("lane connector 5"), std::string::npos) << error;
    EXPECT_NE(error.find("entry_lane 99"), std::string::npos) << error;
  }
  {
    Map map;
    fill_tiny_map(map);
    map.lanes[2].roadblock_id = 21;
    std::string error = finalize_error(map);
    EXPECT_NE(error.find("lane 2 has roadblock_id 21"), std::string::npos) << error;
  }
  {
    Map map;
    fill_tiny_map(map);
    map.lanes[0].roadblock_id = kNoId;  // a lane must belong to a roadblock
    EXPECT_NE(finalize_error(map).find("lane 3"), std::string::npos);
  }
  {
    Map map;
    fill_tiny_map(map);
    map.roadblock_connectors[0].to_roadblock = 7;
    EXPECT_NE(finalize_error(map).find("to_roadblock 7"), std::string::npos);
  }
  {
    Map map;
    fill_tiny_map(map);
    map.lanes[0].left_neighbor = 8;
    EXPECT_NE(finalize_error(map).find("left_neighbor 8"), std::string::npos);
  }
  {
    Map map;
    fill_tiny_map(map);
    map.crosswalks.push_back(MapArea{50, box(0, 0, 1, 1)});
    std::string error = finalize_error(map);
    EXPECT_NE(error.find("duplicate crosswalk id 50"), std::string::npos) << error;
  }
  {
    Map map;
    fill_tiny_map(map);
    map.crosswalks.push_back(MapArea{40, box(0, 0, 1, 1)});  // ids are unique per layer only
    EXPECT_EQ(finalize_error(map), "");
  }
}

TEST(Map, ProximalUsesTheQuerySquare) {
  Map map;
  fill_tiny_map(map);
  map.finalize();
  EXPECT_EQ(map.proximal({5, 2}, 1, MapLayer::lane), (Ids{1, 3}));
  EXPECT_EQ(map.proximal({5, 3}, 0.5, MapLayer::lane), Ids{1});
  EXPECT_EQ(map.proximal({5, 2}, 1, MapLayer::roadblock), Ids{10});
  EXPECT_EQ(map.proximal({5, 2}, 1, MapLayer::lane_connector), Ids{});
  EXPECT_EQ(map.proximal({15, 2}, 0.5, MapLayer::lane_connector), Ids{5});
  EXPECT_EQ(map.proximal({15, 2}, 0.5, MapLayer::intersection), Ids{40});
  EXPECT_EQ(map.proximal({15, 2}, 0.5, MapLayer::crosswalk), Ids{});  // 1 m from x = 14
  EXPECT_EQ(map.proximal({15, 2}, 1, MapLayer::crosswalk), Ids{50});  // square edge on x = 14
  // The square [10, 20] x [-3, 7] touches lanes 1 and 3 at x = 10 and lane 2 at x = 20.
  EXPECT_EQ(map.proximal({15, 2}, 5, MapLayer::lane), (Ids{1, 2, 3}));
  EXPECT_EQ(map.proximal({15, 2}, 4.9, MapLayer::lane), Ids{});
  // A square, not a disc: [10, 16] x [4, 10] touches roadblock 10's corner (10, 4), which lies
  // 3 sqrt 2 m from (13, 7).
  EXPECT_EQ(map.proximal({13, 7}, 3, MapLayer::roadblock), Ids{10});
  EXPECT_EQ(map.proximal({5, 2}, 0, MapLayer::lane), (Ids{1, 3}));  // a point on their shared edge
  EXPECT_EQ(map.proximal({100, 100}, 10, MapLayer::lane), Ids{});
  EXPECT_EQ(map.proximal({100, 100}, 10, MapLayer::walkway), Ids{});
  EXPECT_THROW(map.proximal({NAN, 0}, 1, MapLayer::lane), Error);
  EXPECT_THROW(map.proximal({0, 0}, -1, MapLayer::lane), Error);
}

TEST(Map, ContainingIsStrictInterior) {
  Map map;
  fill_tiny_map(map);
  map.finalize();
  EXPECT_EQ(map.containing({5, 3}, MapLayer::lane), Ids{1});
  EXPECT_EQ(map.containing({5, 1}, MapLayer::lane), Ids{3});
  EXPECT_EQ(map.containing({5, 2}, MapLayer::lane), Ids{});  // on the edge between lanes 1 and 3
  EXPECT_EQ(map.containing({5, 2}, MapLayer::roadblock), Ids{10});
  EXPECT_EQ(map.containing({10, 2}, MapLayer::roadblock), Ids{});  // on the roadblock's edge
  EXPECT_EQ(map.containing({10, 2}, MapLayer::intersection), Ids{});
  EXPECT_EQ(map.containing({13, 2}, MapLayer::intersection), Ids{40});
  EXPECT_EQ(map.containing({13, 2}, MapLayer::crosswalk), Ids{50});
  EXPECT_EQ(map.containing({13, 2}, MapLayer::lane_connector), Ids{5});
  EXPECT_EQ(map.containing({13, 2}, MapLayer::roadblock_connector), Ids{30});
  EXPECT_EQ(map.containing({100, 100}, MapLayer::lane), Ids{});
}

TEST(Map, BadPolygonNamesTheObject) {
  Map map;
  fill_tiny_map(map);
  map.crosswalks[0].polygon = {{0, 0}, {1, 1}};
  map.finalize();
  try {
    map.containing({0, 0}, MapLayer::crosswalk);
    FAIL() << "no error for a two-vertex polygon";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("crosswalk 50"), std::string::npos) << e.what();
  }
  EXPECT_THROW(map.proximal({0, 0}, 1, MapLayer::crosswalk), Error);  // reported again
  EXPECT_EQ(map.containing({5, 3}, MapLayer::lane), Ids{1});         // other layers unaffected
}

TEST(Map, ConcurrentFirstQueriesAgree) {
  Map map;
  fill_tiny_map(map);
  map.finalize();
  auto run = [&](std::vector<Ids>& out) {
    for (int k = 0; k < 200; ++k) {
      Vec2 p{-2 + 0.17 * k, -6 + 0.08 * k};
      for (MapLayer layer : {MapLayer::lane, MapLayer::intersection, MapLayer::crosswalk}) {
        out.push_back(map.proximal(p, 1.5, layer));
        out.push_back(map.containing(p, layer));
      }
    }
  };
  std::vector<Ids> first, second, serial;
  std::thread a(run, std::ref(first)), b(run, std::ref(second));
  a.join();
  b.join();
  run(serial);
  EXPECT_EQ(first, serial);
  EXPECT_EQ(second, serial);
  size_t found = 0;
  for (const Ids& ids : serial) found += !ids.empty();
  EXPECT_GT(found, 100u);
}

}  // namespace
}  // namespace sgdrive
