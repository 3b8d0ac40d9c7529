#include "scene/map.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "common/error.h"
#include "geometry/geos.h"

namespace sgdrive {
namespace {

constexpr std::array<MapLayer, kMapLayerCount> kAllLayers = {
    MapLayer::lane,         MapLayer::lane_connector, MapLayer::roadblock,
    MapLayer::roadblock_connector, MapLayer::intersection, MapLayer::crosswalk,
    MapLayer::walkway,      MapLayer::carpark_area,   MapLayer::stop_line};

// Calls f with the vector holding `layer` (every element type has .id and .polygon).
template <typename F>
decltype(auto) visit_layer(const Map& map, MapLayer layer, F&& f) {
  switch (layer) {
    case MapLayer::lane: return f(map.lanes);
    case MapLayer::lane_connector: return f(map.lane_connectors);
    case MapLayer::roadblock: return f(map.roadblocks);
    case MapLayer::roadblock_connector: return f(map.roadblock_connectors);
    case MapLayer::intersection: return f(map.intersections);
    case MapLayer::crosswalk: return f(map.crosswalks);
    case MapLayer::walkway: return f(map.walkways);
    case MapLayer::carpark_area: return f(map.carpark_areas);
    case MapLayer::stop_line: return f(map.stop_lines);
  }
  fail("unknown map layer {}", int(layer));
}

using IdIndex = std::unordered_map<MapId, size_t>;

template <typename T>
void index_ids(const std::string& map_name, const char* layer_name, const std::vector<T>& objects,
               IdIndex& at) {
  at.clear();
  for (size_t i = 0; i < objects.size(); ++i)
    if (!at.emplace(objects[i].id, i).second)
      fail("map '{}': duplicate {} id {}", map_name, layer_name, objects[i].id);
}

}  // namespace

const char* to_string(MapLayer layer) {
  switch (layer) {
    case MapLayer::lane: return "lane";
    case MapLayer::lane_connector: return "lane_connector";
    case MapLayer::roadblock: return "roadblock";
    case MapLayer::roadblock_connector: return "roadblock_connector";
    case MapLayer::intersection: return "intersection";
    case MapLayer::crosswalk: return "crosswalk";
    case MapLayer::walkway: return "walkway";
    case MapLayer::carpark_area: return "carpark_area";
    case MapLayer::stop_line: return "stop_line";
  }
  return "unknown";
}

// ---- finalize ------------------------------------------------------------------------------

void Map::finalize() {
  at_.assign(kMapLayerCount, {});
  for (MapLayer layer : kAllLayers)
    visit_layer(*this, layer, [&](const auto& objects) {
      index_ids(name, to_string(layer), objects, at_[size_t(layer)]);
    });
  index_ids(name, "boundary", boundaries, boundary_at_);

  // `ref` must name an object of `target` (kNoId allowed unless `required`).
  auto check = [&](const char* owner, MapId owner_id, const char* field, MapId ref, const IdIndex& target,
                   const char* target_name, bool required = false) {
    if (ref == kNoId && !required) return;
    if (!target.count(ref))
      fail("map '{}': {} {} has {} {}, which is not a {} of this map", name, owner, owner_id, field, ref,
           target_name);
  };
  auto layer_at = [&](MapLayer layer) -> const IdIndex& { return at_[size_t(layer)]; };
  const IdIndex& lane_ids = layer_at(MapLayer::lane);
  const IdIndex& roadblock_ids = layer_at(MapLayer::roadblock);

  for (const Lane& l : lanes) {
    check("lane", l.id, "roadblock_id", l.roadblock_id, roadblock_ids, "roadblock", true);
    check("lane", l.id, "left_neighbor", l.left_neighbor, lane_ids, "lane");
    check("lane", l.id, "right_neighbor", l.right_neighbor, lane_ids, "lane");
    check("lane", l.id, "left_boundary", l.left_boundary, boundary_at_, "boundary");
    check("lane", l.id, "right_boundary", l.right_boundary, boundary_at_, "boundary");
  }
  for (const LaneConnector& c : lane_connectors) {
    check("lane connector", c.id, "exit_lane", c.exit_lane, lane_ids, "lane", true);
    check("lane connector", c.id, "entry_lane", c.entry_lane, lane_ids, "lane", true);
    check("lane connector", c.id, "roadblock_connector_id", c.roadblock_connector_id,
          layer_at(MapLayer::roadblock_connector), "roadblock connector");
    for (MapId s : c.stop_line_ids)
      check("lane connector", c.id, "stop line", s, layer_at(MapLayer::stop_line), "stop line", true);
  }
  for (const RoadblockConnector& r : roadblock_connectors) {
    check("roadblock connector", r.id, "from_roadblock", r.from_roadblock, roadblock_ids, "roadblock");
    check("roadblock connector", r.id, "to_roadblock", r.to_roadblock, roadblock_ids, "roadblock");
    check("roadblock connector", r.id, "intersection_id", r.intersection_id, layer_at(MapLayer::intersection),
          "intersection");
  }

  // Reverse links, rebuilt from the forward ones (see map.h).
  for (Lane& l : lanes) l.successors.clear(), l.predecessors.clear();
  for (Roadblock& r : roadblocks) r.lane_ids.clear(), r.successors.clear(), r.predecessors.clear();
  for (RoadblockConnector& r : roadblock_connectors) r.lane_connector_ids.clear();
  for (const LaneConnector& c : lane_connectors) {
    lanes[lane_ids.at(c.exit_lane)].successors.push_back(c.id);
    lanes[lane_ids.at(c.entry_lane)].predecessors.push_back(c.id);
    if (c.roadblock_connector_id != kNoId)
      roadblock_connectors[layer_at(MapLayer::roadblock_connector).at(c.roadblock_connector_id)]
          .lane_connector_ids.push_back(c.id);
  }
  for (const Lane& l : lanes) roadblocks[roadblock_ids.at(l.roadblock_id)].lane_ids.push_back(l.id);
  for (Roadblock& r : roadblocks)
    std::stable_sort(r.lane_ids.begin(), r.lane_ids.end(), [&](MapId a, MapId b) {
      return lanes[lane_ids.at(a)].lane_index < lanes[lane_ids.at(b)].lane_index;
    });
  for (const RoadblockConnector& r : roadblock_connectors) {
    if (r.from_roadblock != kNoId) roadblocks[roadblock_ids.at(r.from_roadblock)].successors.push_back(r.id);
    if (r.to_roadblock != kNoId) roadblocks[roadblock_ids.at(r.to_roadblock)].predecessors.push_back(r.id);
  }
}

// ---- lookups -------------------------------------------------------------------------------

template <typename T>
const T* Map::find(const std::vector<T>& objects, MapLayer layer, MapId id) const {
  if (at_.empty()) return nullptr;  // not finalized
  const IdIndex& at = at_[size_t(layer)];
  auto it = at.find(id);
  return it == at.end() ? nullptr : &objects[it->second];
}

const Lane* Map::lane(MapId id) const { return find(lanes, MapLayer::lane, id); }
const LaneConnector* Map::lane_connector(MapId id) const {
  return find(lane_connectors, MapLayer::lane_connector, id);
}
const Roadblock* Map::roadblock(MapId id) const { return find(roadblocks, MapLayer::roadblock, id); }
const RoadblockConnector* Map::roadblock_connector(MapId id) const {
  return find(roadblock_connectors, MapLayer::roadblock_connector, id);
}
const Boundary* Map::boundary(MapId id) const {
  auto it = boundary_at_.find(id);
  return it == boundary_at_.end() ? nullptr : &boundaries[it->second];
}

const Ring& Map::polygon(MapLayer layer, MapId id) const {
  const Ring* ring = visit_layer(*this, layer, [&](const auto& objects) -> const Ring* {
    const auto* object = find(objects, layer, id);
    return object ? &object->polygon : nullptr;
  });
  if (!ring) fail("map '{}': no {} with id {}", name, to_string(layer), id);
  return *ring;
}

size_t Map::size(MapLayer layer) const {
  return visit_layer(*this, layer, [](const auto& objects) { return objects.size(); });
}

Bounds Map::bounds() const {
  Bounds b;
  for (MapLayer layer : kAllLayers)
    visit_layer(*this, layer, [&](const auto& objects) {
      for (const auto& o : objects) b.extend(bounds_of(o.polygon));
    });
  return b;
}

// ---- spatial index -------------------------------------------------------------------------

// Objects of one layer with a polygon: an STRtree over their bounds for the candidates, prepared
// GEOS polygons for the exact test (the same predicates as Shapely, docs/reference/navsim.md §4).
struct Map::LayerIndex {
  std::once_flag built;
  STRtree tree;
  std::vector<PreparedGeometry> shapes;  // tree item i is shapes[i], object ids[i]
  std::vector<MapId> ids;
  std::string error;  // why the layer could not be indexed; empty when it was
};

struct Map::Index {
  std::array<LayerIndex, kMapLayerCount> layers;
};

const Map::LayerIndex& Map::layer_index(MapLayer layer) const {
  std::call_once(index_once_, [this] { index_ = std::make_shared<Index>(); });
  LayerIndex& index = index_->layers[size_t(layer)];
  // Errors are kept, not thrown out of call_once (that hangs later callers on some platforms,
  // GCC bug 66146); every query of a layer that failed reports the same error.
  std::call_once(index.built, [&] {
    try {
      visit_layer(*this, layer, [&](const auto& objects) {
        for (const auto& o : objects) {
          if (o.polygon.empty()) continue;  // an object without a polygon is never returned
          try {
            index.shapes.emplace_back(Geometry::polygon(o.polygon));
          } catch (const Error& e) {
            fail("map '{}': {} {} has a bad polygon: {}", name, to_string(layer), o.id, e.what());
          }
          index.tree.insert(bounds_of(o.polygon), index.ids.size());
          index.ids.push_back(o.id);
        }
      });
    } catch (const std::exception& e) {
      index.error = e.what();
    }
  });
  if (!index.error.empty()) throw Error(index.error);
  return index;
}

namespace {
template <typename Keep>
std::vector<MapId> matching_ids(const std::vector<size_t>& candidates, const std::vector<MapId>& ids, Keep&& keep) {
  std::vector<MapId> out;
  for (size_t i : candidates)
    if (keep(i)) out.push_back(ids[i]);
  std::sort(out.begin(), out.end());
  return out;
}
}  // namespace

std::vector<MapId> Map::proximal(Vec2 p, double radius, MapLayer layer) const {
  require(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(radius) && radius >= 0,
          "map '{}': proximal query at ({}, {}) with radius {}", name, p.x, p.y, radius);
  const LayerIndex& index = layer_index(layer);
  Bounds square{p.x - radius, p.y - radius, p.x + radius, p.y + radius};
  Geometry window = radius > 0 ? Geometry::rectangle(square) : Geometry::point(p);
  return matching_ids(index.tree.query(square), index.ids,
                      [&](size_t i) { return index.shapes[i].intersects(window); });
}

std::vector<MapId> Map::containing(Vec2 p, MapLayer layer) const {
  require(std::isfinite(p.x) && std::isfinite(p.y), "map '{}': containing query at ({}, {})", name, p.x, p.y);
  const LayerIndex& index = layer_index(layer);
  return matching_ids(index.tree.query(Bounds{p.x, p.y, p.x, p.y}), index.ids,
                      [&](size_t i) { return index.shapes[i].contains_point(p); });
}

}  // namespace sgdrive
