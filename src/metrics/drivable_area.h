// The drivable-area map of the metric cache (docs/reference/navsim.md §8 last paragraph) and the point queries
// the scorer's geometry needs (docs/reference/navsim.md §4: MULTIPLE_LANES, NON_DRIVABLE, ONCOMING).
#pragma once

#include <vector>

#include "geometry/geos.h"
#include "metrics/ray_crossing.h"
#include "scene/map.h"
#include "scene/route.h"

namespace sgdrive {

// The five layers of NAVSIM's drivable-area map (docs/reference/navsim.md §4).
enum class DrivableLayer { roadblock, lane, lane_connector, intersection, carpark_area };

class DrivableAreaMap {
 public:
  struct Polygon {
    MapId id = kNoId;  // the map object's id: the polygon's token
    DrivableLayer layer = DrivableLayer::roadblock;
    IndexedRing ring;
    // Strict interior, GEOS's answer: decided by ray crossing, and by a GEOS polygon built for
    // the query where that cannot decide (a point within rounding of an edge, which is rare).
    bool contains(Vec2 p) const {
      const RingLocation location = ring.locate(p);
      return location == RingLocation::undecided ? contains_by_geos(p) : location == RingLocation::interior;
    }
    bool contains_by_geos(Vec2 p) const;
  };

  DrivableAreaMap() = default;
  // The map objects whose polygon intersects the axis-aligned square of half-size `radius` around
  // `center` (touching counts): roadblocks, all lanes of those roadblocks, the lane connectors of
  // intersecting roadblock connectors (whose own polygons are left out), intersections and car
  // parks. NAVSIM centres the 100 m square on the ego box centre.
  DrivableAreaMap(const Map& map, Vec2 center, double radius = 100);

  const std::vector<Polygon>& polygons() const { return polygons_; }
  // Polygons containing p in their strict interior (a point on an edge is outside), ascending.
  // GEOS's answer, mostly computed without GEOS (ray_crossing.h): the scorer's hottest query.
  std::vector<size_t> containing(Vec2 p) const;
  // Whether some polygon of `layer` contains p strictly.
  bool in_layer(Vec2 p, DrivableLayer layer) const;

 private:
  void add(MapId id, DrivableLayer layer, const Ring& ring);
  std::vector<Polygon> polygons_;  // a few dozen within ±100 m: scanned, each ring indexed by y
};

inline bool is_lane_layer(DrivableLayer layer) {
  return layer == DrivableLayer::lane || layer == DrivableLayer::lane_connector;
}

// The route's lanes and lane connectors as a map-layer-aware lookup (ONCOMING, docs/reference/navsim.md §4).
struct RouteLaneIds {
  std::vector<LaneGraphNode> lanes;  // route order
  bool contains(MapId id, bool is_connector) const;
};

}  // namespace sgdrive
