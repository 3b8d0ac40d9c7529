#include "metrics/pdm_geometry.h"

#include <algorithm>

#include "common/error.h"
#include "geometry/convex_intersection.h"
#include "scene/ego_vehicle.h"

namespace sgdrive {
namespace {

bool is_area_layer(DrivableLayer layer) {
  return layer == DrivableLayer::roadblock || layer == DrivableLayer::intersection ||
         layer == DrivableLayer::carpark_area;
}

// The six points of one step that the flags test (docs/reference/navsim.md §4), as bits of a mask: the four
// corners, the box centre and the rear axle.
constexpr unsigned kCorners = 0b1111, kCenter = 1u << 4, kRearAxle = 1u << 5;

// A drivable-area polygon near the footprint and which of the step's points it holds strictly.
struct Containment {
  const DrivableAreaMap::Polygon* polygon;
  unsigned points;  // bits as above
};

// docs/reference/navsim.md §4 MULTIPLE_LANES: corners touch more than one lane polygon and no lane holds all four.
bool in_multiple_lanes(const std::vector<Containment>& near) {
  int lanes_touched = 0;
  for (const Containment& c : near) {
    if (!is_lane_layer(c.polygon->layer) || !(c.points & kCorners)) continue;
    if ((c.points & kCorners) == kCorners) return false;
    ++lanes_touched;
  }
  return lanes_touched > 1;
}

// docs/reference/navsim.md §4 NON_DRIVABLE: some corner lies in no roadblock, intersection or car park.
bool off_drivable_area(const std::vector<Containment>& near) {
  unsigned covered = 0;
  for (const Containment& c : near)
    if (is_area_layer(c.polygon->layer)) covered |= c.points;
  return (covered & kCorners) != kCorners;
}

// docs/reference/navsim.md §4 ONCOMING: the centre is in no lane or lane connector of the route.
bool on_oncoming_lane(const std::vector<Containment>& near, const RouteLaneIds& route) {
  return std::none_of(near.begin(), near.end(), [&](const Containment& c) {
    return (c.points & kCenter) && is_lane_layer(c.polygon->layer) &&
           route.contains(c.polygon->id, c.polygon->layer == DrivableLayer::lane_connector);
  });
}

bool in_intersection(const std::vector<Containment>& near, unsigned point) {
  return std::any_of(near.begin(), near.end(), [&](const Containment& c) {
    return (c.points & point) && c.polygon->layer == DrivableLayer::intersection;
  });
}

// The corners' bounds hold the centre and the rear axle too.
Bounds footprint_bounds(const PdmStep& step) { return quad_bounds(step.corners); }

PdmStep footprint_step(const EgoState& state) {
  require(std::isfinite(state.x) && std::isfinite(state.y) && std::isfinite(state.heading),
          "pdm_geometry: non-finite ego pose at t = {} us", state.time_us);
  PdmStep step;
  step.rear_axle = SE2(state.x, state.y, state.heading);
  OrientedBox box = ego_vehicle::footprint(step.rear_axle);
  step.corners = box.corners();
  step.center = box.center.position();
  return step;
}

// Point-in-polygon queries dominate the scorer: each polygon near the footprint is asked once
// per point, and the flags read the answers (`near` is scratch space, reused across steps).
void classify(PdmStep& step, const std::vector<const DrivableAreaMap::Polygon*>& candidates,
              const RouteLaneIds& route, std::vector<Containment>& near) {
  near.clear();
  const Bounds bounds = footprint_bounds(step);
  for (const DrivableAreaMap::Polygon* polygon : candidates) {
    if (!polygon->ring.bounds().intersects(bounds)) continue;
    unsigned points = 0;
    for (size_t c = 0; c < 4; ++c)
      if (polygon->contains(step.corners[c])) points |= 1u << c;
    if (polygon->contains(step.center)) points |= kCenter;
    if (polygon->layer == DrivableLayer::intersection && polygon->contains(step.rear_axle.position()))
      points |= kRearAxle;
    if (points) near.push_back({polygon, points});
  }
  step.multiple_lanes = in_multiple_lanes(near);
  step.non_drivable = off_drivable_area(near);
  step.oncoming = on_oncoming_lane(near, route);
  step.in_intersection = in_intersection(near, kRearAxle);
  step.center_in_intersection = in_intersection(near, kCenter);
}

}  // namespace

PdmGeometry pdm_geometry(const std::vector<EgoState>& states, const MetricCache& cache) {
  PdmGeometry geometry;
  geometry.steps.reserve(states.size());
  for (const EgoState& state : states) geometry.steps.push_back(footprint_step(state));
  // A second of driving spans a few tens of metres: its polygons are found once among the whole
  // map's, and each step's among those.
  constexpr size_t kStepsPerChunk = 10;
  std::vector<const DrivableAreaMap::Polygon*> candidates;
  std::vector<Containment> near;
  for (size_t first = 0; first < states.size(); first += kStepsPerChunk) {
    const size_t last = std::min(states.size(), first + kStepsPerChunk);
    Bounds chunk;
    for (size_t t = first; t < last; ++t) chunk.extend(footprint_bounds(geometry.steps[t]));
    candidates.clear();
    for (const DrivableAreaMap::Polygon& polygon : cache.drivable_area.polygons())
      if (polygon.ring.bounds().intersects(chunk)) candidates.push_back(&polygon);
    for (size_t t = first; t < last; ++t) classify(geometry.steps[t], candidates, cache.route_lanes, near);
  }
  return geometry;
}

double relative_angle(const SE2& pose, Vec2 p) {
  Vec2 offset = p - pose.position();
  return std::acos(dot(pose.forward(), offset / offset.norm()));
}

}  // namespace sgdrive
