// The HD map with nuPlan's layers (docs/reference/navsim.md §11.2), one model for simworld towns and imported
// nuPlan GeoPackages. Objects carry integer ids (nuPlan fids); ids are unique within a layer.
// The road graph: lane -> lane connectors (lane.successors) -> lane (connector.entry_lane).
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

#include "geometry/polygon.h"
#include "geometry/polyline.h"

namespace sgdrive {

using MapId = int64_t;
constexpr MapId kNoId = -1;

enum class MapLayer : uint8_t {
  lane,
  lane_connector,
  roadblock,
  roadblock_connector,
  intersection,
  crosswalk,
  walkway,
  carpark_area,
  stop_line,
};
constexpr size_t kMapLayerCount = 9;
const char* to_string(MapLayer layer);

// Painted lines and kerbs (nuPlan `boundaries`); the camera draws them.
enum class BoundaryType : uint8_t { road_edge, lane_dashed, lane_solid, center_double };

struct Boundary {
  MapId id = kNoId;
  BoundaryType type = BoundaryType::lane_dashed;
  Polyline line;
};

struct Lane {
  MapId id = kNoId;
  MapId roadblock_id = kNoId;
  int lane_index = 0;                 // 0 = leftmost lane of its roadblock, increasing to the right
  Polyline baseline;                  // centerline in the direction of travel
  Ring polygon;
  double speed_limit_mps = 0;         // 0 = unknown
  MapId left_neighbor = kNoId;        // adjacent lane of the same roadblock (same direction)
  MapId right_neighbor = kNoId;
  MapId left_boundary = kNoId, right_boundary = kNoId;
  std::vector<MapId> successors;      // lane connectors leaving this lane
  std::vector<MapId> predecessors;    // lane connectors entering this lane
};

enum class TurnType : uint8_t { straight, left, right, u_turn };

struct LaneConnector {
  MapId id = kNoId;
  MapId roadblock_connector_id = kNoId;
  MapId exit_lane = kNoId;            // the lane it leaves (predecessor)
  MapId entry_lane = kNoId;           // the lane it enters (successor)
  Polyline baseline;
  Ring polygon;
  double speed_limit_mps = 0;
  TurnType turn = TurnType::straight;
  bool has_traffic_light = false;     // its status appears in Frame::traffic_lights
  std::vector<MapId> stop_line_ids;
};

struct Roadblock {
  MapId id = kNoId;
  Ring polygon;
  std::vector<MapId> lane_ids;        // ordered by lane_index
  std::vector<MapId> successors;      // roadblock connectors
  std::vector<MapId> predecessors;
};

struct RoadblockConnector {
  MapId id = kNoId;
  Ring polygon;
  std::vector<MapId> lane_connector_ids;
  MapId from_roadblock = kNoId, to_roadblock = kNoId;
  MapId intersection_id = kNoId;
};

// Intersections, crosswalks, walkways and car parks are polygons with an id.
struct MapArea {
  MapId id = kNoId;
  Ring polygon;
};

enum class StopLineType : uint8_t { traffic_light, stop_sign, ped_crossing, yield, other };

struct StopLine {
  MapId id = kNoId;
  StopLineType type = StopLineType::traffic_light;
  Ring polygon;
};

class Map {
 public:
  std::string name;
  std::vector<Lane> lanes;
  std::vector<LaneConnector> lane_connectors;
  std::vector<Roadblock> roadblocks;
  std::vector<RoadblockConnector> roadblock_connectors;
  std::vector<MapArea> intersections, crosswalks, walkways, carpark_areas;
  std::vector<StopLine> stop_lines;
  std::vector<Boundary> boundaries;

  Map() = default;
  Map(const Map&) = delete;
  Map& operator=(const Map&) = delete;

  // Call once after the layers are filled (generator or loader) and before any query: builds the
  // id lookups, checks references (a duplicated id within a layer or a dangling id throws Error
  // naming the map, the object and the id; kNoId means "none" where a reference is optional) and
  // derives the reverse graph links from the forward ones, replacing whatever they held:
  //   Lane::successors / predecessors       <- LaneConnector::exit_lane / entry_lane
  //   Roadblock::lane_ids (by lane_index)   <- Lane::roadblock_id
  //   Roadblock::successors / predecessors  <- RoadblockConnector::from_roadblock / to_roadblock
  //   RoadblockConnector::lane_connector_ids <- LaneConnector::roadblock_connector_id
  // Lists follow the order of the layer vectors.
  void finalize();

  const Lane* lane(MapId id) const;                        // nullptr when absent
  const LaneConnector* lane_connector(MapId id) const;
  const Roadblock* roadblock(MapId id) const;
  const RoadblockConnector* roadblock_connector(MapId id) const;
  const Boundary* boundary(MapId id) const;
  const Ring& polygon(MapLayer layer, MapId id) const;     // throws Error when absent
  size_t size(MapLayer layer) const;

  // Ids of the objects whose polygon intersects the axis-aligned square of half-size `radius`
  // around p (nuPlan's "proximal" query, docs/reference/navsim.md §11.2; touching counts). Sorted by id.
  std::vector<MapId> proximal(Vec2 p, double radius, MapLayer layer) const;
  // Ids of the objects whose polygon contains p in its interior (Shapely's contains: a point on
  // the boundary is outside, docs/reference/navsim.md §4). Sorted by id.
  // Both queries are thread-safe; each layer's spatial index (an STRtree over GEOS prepared
  // polygons) is built on the first query of that layer, from the layers as they are then.
  std::vector<MapId> containing(Vec2 p, MapLayer layer) const;

  // Union of the bounds of every polygon.
  Bounds bounds() const;

 private:
  struct Index;       // one LayerIndex per MapLayer
  struct LayerIndex;  // built on first use, under its own std::once_flag
  const LayerIndex& layer_index(MapLayer layer) const;
  mutable std::once_flag index_once_;
  mutable std::shared_ptr<Index> index_;
  template <typename T>
  const T* find(const std::vector<T>& objects, MapLayer layer, MapId id) const;

  // Index of each id in its layer's vector, per MapLayer (filled by finalize()).
  std::vector<std::unordered_map<MapId, size_t>> at_;
  std::unordered_map<MapId, size_t> boundary_at_;
};

}  // namespace sgdrive
