#include "metrics/pdm_geometry.h"

#include <algorithm>
#include <map>

#include "common/error.h"
#include "scene/ego_vehicle.h"

namespace sgdrive {
namespace {

bool is_area_layer(DrivableLayer layer) {
  return layer == DrivableLayer::roadblock || layer == DrivableLayer::intersection ||
         layer == DrivableLayer::carpark_area;
}

using Hits = std::vector<size_t>;  // drivable-area polygons containing a point

bool any_in_layer(const Hits& hits, const DrivableAreaMap& area, DrivableLayer layer) {
  return std::any_of(hits.begin(), hits.end(), [&](size_t i) { return area.polygons()[i].layer == layer; });
}

// navsim.md §4 MULTIPLE_LANES: corners touch more than one lane polygon and no lane holds all four.
bool in_multiple_lanes(const std::array<Hits, 4>& corner_hits, const DrivableAreaMap& area) {
  std::map<size_t, int> corners_per_lane;
  for (const Hits& hits : corner_hits)
    for (size_t i : hits)
      if (is_lane_layer(area.polygons()[i].layer)) ++corners_per_lane[i];
  bool one_lane_holds_all = std::any_of(corners_per_lane.begin(), corners_per_lane.end(),
                                        [](const auto& entry) { return entry.second == 4; });
  return corners_per_lane.size() > 1 && !one_lane_holds_all;
}

// navsim.md §4 NON_DRIVABLE: some corner lies in no roadblock, intersection or car park.
bool off_drivable_area(const std::array<Hits, 4>& corner_hits, const DrivableAreaMap& area) {
  return std::any_of(corner_hits.begin(), corner_hits.end(), [&](const Hits& hits) {
    return std::none_of(hits.begin(), hits.end(), [&](size_t i) { return is_area_layer(area.polygons()[i].layer); });
  });
}

// navsim.md §4 ONCOMING: the centre is in no lane or lane connector of the route.
bool on_oncoming_lane(const Hits& center_hits, const MetricCache& cache) {
  const DrivableAreaMap& area = cache.drivable_area;
  return std::none_of(center_hits.begin(), center_hits.end(), [&](size_t i) {
    const DrivableAreaMap::Polygon& polygon = area.polygons()[i];
    return is_lane_layer(polygon.layer) &&
           cache.route_lanes.contains(polygon.id, polygon.layer == DrivableLayer::lane_connector);
  });
}

PdmStep pdm_step(const EgoState& state, const MetricCache& cache) {
  require(std::isfinite(state.x) && std::isfinite(state.y) && std::isfinite(state.heading),
          "pdm_geometry: non-finite ego pose at t = {} us", state.time_us);
  PdmStep step;
  step.rear_axle = SE2(state.x, state.y, state.heading);
  OrientedBox box = ego_vehicle::footprint(step.rear_axle);
  step.corners = box.corners();
  step.center = box.center.position();
  step.footprint = Geometry::from_box(box);
  // Point-in-polygon queries dominate the scorer: each point is queried once and its hits shared.
  const DrivableAreaMap& area = cache.drivable_area;
  Bounds footprint_bounds;  // holds the corners, the centre and the rear axle
  for (Vec2 corner : step.corners) footprint_bounds.extend(corner);
  const std::vector<size_t> near = area.candidates(footprint_bounds);
  std::array<Hits, 4> corner_hits;
  for (size_t c = 0; c < 4; ++c) corner_hits[c] = area.containing(step.corners[c], near);
  const Hits center_hits = area.containing(step.center, near);
  step.multiple_lanes = in_multiple_lanes(corner_hits, area);
  step.non_drivable = off_drivable_area(corner_hits, area);
  step.oncoming = on_oncoming_lane(center_hits, cache);
  step.in_intersection = area.in_layer(step.rear_axle.position(), DrivableLayer::intersection, near);
  step.center_in_intersection = any_in_layer(center_hits, area, DrivableLayer::intersection);
  return step;
}

}  // namespace

PdmGeometry pdm_geometry(const std::vector<EgoState>& states, const MetricCache& cache) {
  PdmGeometry geometry;
  geometry.steps.reserve(states.size());
  for (const EgoState& state : states) geometry.steps.push_back(pdm_step(state, cache));
  return geometry;
}

double relative_angle(const SE2& pose, Vec2 p) {
  Vec2 offset = p - pose.position();
  return std::acos(dot(pose.forward(), offset / offset.norm()));
}

}  // namespace sgdrive
