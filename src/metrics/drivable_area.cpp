#include "metrics/drivable_area.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"

namespace sgdrive {

DrivableAreaMap::DrivableAreaMap(const Map& map, Vec2 center, double radius) {
  for (MapId id : map.proximal(center, radius, MapLayer::roadblock)) {
    add(id, DrivableLayer::roadblock, map.roadblock(id)->polygon);
    for (MapId lane : map.roadblock(id)->lane_ids) add(lane, DrivableLayer::lane, map.lane(lane)->polygon);
  }
  for (MapId id : map.proximal(center, radius, MapLayer::roadblock_connector))
    for (MapId connector : map.roadblock_connector(id)->lane_connector_ids)
      add(connector, DrivableLayer::lane_connector, map.lane_connector(connector)->polygon);
  for (MapId id : map.proximal(center, radius, MapLayer::intersection))
    add(id, DrivableLayer::intersection, map.polygon(MapLayer::intersection, id));
  for (MapId id : map.proximal(center, radius, MapLayer::carpark_area))
    add(id, DrivableLayer::carpark_area, map.polygon(MapLayer::carpark_area, id));
}

void DrivableAreaMap::add(MapId id, DrivableLayer layer, const Ring& ring) {
  const size_t distinct = ring.size() - (ring.size() > 1 && ring.front() == ring.back() ? 1 : 0);
  require(distinct >= 3, "drivable area: polygon {} has {} distinct vertices, a ring needs at least 3", id, distinct);
  for (Vec2 p : ring)
    require(std::isfinite(p.x) && std::isfinite(p.y), "drivable area: polygon {} has a non-finite vertex ({}, {})",
            id, p.x, p.y);
  polygons_.push_back({id, layer, IndexedRing(ring)});
}

bool DrivableAreaMap::Polygon::contains_by_geos(Vec2 p) const {
  return Geometry::polygon(ring.closed_ring()).contains_point(p);
}

std::vector<size_t> DrivableAreaMap::containing(Vec2 p) const {
  require(std::isfinite(p.x) && std::isfinite(p.y), "drivable area: query point ({}, {}) is not finite", p.x, p.y);
  std::vector<size_t> hits;
  for (size_t i = 0; i < polygons_.size(); ++i)
    if (polygons_[i].contains(p)) hits.push_back(i);
  return hits;
}

bool DrivableAreaMap::in_layer(Vec2 p, DrivableLayer layer) const {
  require(std::isfinite(p.x) && std::isfinite(p.y), "drivable area: query point ({}, {}) is not finite", p.x, p.y);
  return std::any_of(polygons_.begin(), polygons_.end(),
                     [&](const Polygon& polygon) { return polygon.layer == layer && polygon.contains(p); });
}

bool RouteLaneIds::contains(MapId id, bool is_connector) const {
  return std::find(lanes.begin(), lanes.end(), LaneGraphNode{id, is_connector}) != lanes.end();
}

}  // namespace sgdrive
