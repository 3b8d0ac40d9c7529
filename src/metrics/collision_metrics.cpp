#include "metrics/collision_metrics.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <string>

#include "common/error.h"

namespace sgdrive {
namespace {

// docs/reference/navsim.md §4: each token stands for the object as first seen in the observation; its class,
// velocity and heading then are what the classifiers use. Looked up per contact, not tabulated
// per trajectory: contacts are rare and a table of every token cost more than the rest of NC.
const WorldObject& first_seen_object(const Observation& observation, const std::string& token) {
  for (const OccupancyMap& step : observation.steps)
    for (const WorldObject& object : step.objects())
      if (object.token == token) return object;
  fail("NC: token '{}' is in no step of the observation", token);
}

double speed(const EgoState& state) { return std::hypot(state.vx, state.vy); }

void check_sizes(const std::vector<EgoState>& states, const PdmGeometry& geometry,
                 const MetricCache& cache, const char* metric) {
  require(geometry.steps.size() == states.size(), "{}: {} geometry steps for {} states", metric,
          geometry.steps.size(), states.size());
  require(cache.observation.steps.size() >= states.size(),
          "{}: metric cache '{}' has {} observation steps for {} states", metric, cache.token,
          cache.observation.steps.size(), states.size());
}

// docs/reference/navsim.md §5 NC, rules 1-5 for one contact at step t: whether the ego is at fault.
bool ego_at_fault(const EgoState& state, const PdmStep& step, const OccupancyMap& occupancy,
                  size_t entry, const WorldObject& first) {
  constexpr double kStoppedSpeed = 0.05;  // m/s, rules 1 and 2
  if (speed(state) <= kStoppedSpeed) return false;                                 // STOPPED_EGO
  if (!is_dynamic(first.cls) || first.velocity.norm() <= kStoppedSpeed) return true;  // STOPPED_TRACK
  const Geometry polygon = occupancy.polygon(entry);
  if (is_behind(step.rear_axle, polygon.centroid())) return false;                 // ACTIVE_REAR
  Geometry front_bumper = Geometry::linestring({step.corners[0], step.corners[3]});  // FL-FR
  if (front_bumper.intersects(polygon)) return true;                               // ACTIVE_FRONT
  return step.multiple_lanes || step.non_drivable;                                 // ACTIVE_LATERAL
}

}  // namespace

double no_at_fault_collisions(const std::vector<EgoState>& states, const PdmGeometry& geometry,
                              const MetricCache& cache) {
  check_sizes(states, geometry, cache, "NC");
  std::set<std::string> not_at_fault;  // NC's ignore list: later contacts with these are skipped
  double score = 1;
  for (size_t t = 0; t < states.size(); ++t) {
    const OccupancyMap& occupancy = cache.observation.steps[t];
    for (size_t entry : occupancy.intersecting(geometry.steps[t].corners)) {
      if (occupancy.is_red_light(entry)) continue;  // red lights never count for NC (§5)
      const std::string& token = occupancy.token(entry);
      if (not_at_fault.count(token)) continue;
      const WorldObject& first = first_seen_object(cache.observation, token);
      if (!ego_at_fault(states[t], geometry.steps[t], occupancy, entry, first)) {
        not_at_fault.insert(token);
        continue;
      }
      score = std::min(score, is_dynamic(first.cls) ? 0.0 : 0.5);
    }
  }
  return score;
}

double time_to_collision_within_bound(const std::vector<EgoState>& states,
                                      const PdmGeometry& geometry, const MetricCache& cache) {
  check_sizes(states, geometry, cache, "TTC");
  constexpr double kMovingSpeed = 0.005;      // m/s: below it no contact counts (§5 TTC)
  constexpr int kProjectionSteps[] = {0, 3, 6, 9};  // 0, 0.3, 0.6, 0.9 s
  constexpr size_t kLastProjection = 9;
  // NAVSIM evaluates num_poses - 9 + 1 steps when its observation ends at the horizon (v2: 0..31).
  const size_t evaluated = std::min(states.size(), cache.observation.steps.size() - kLastProjection);
  std::set<std::string> ignored;  // TTC's own ignore list, separate from NC's
  for (size_t t = 0; t < evaluated; ++t) {
    const PdmStep& step = geometry.steps[t];
    double s = speed(states[t]);
    if (s < kMovingSpeed) continue;
    bool off_single_lane = step.multiple_lanes || step.non_drivable || step.in_intersection;
    const Vec2 heading = step.rear_axle.forward();
    for (int f : kProjectionSteps) {
      const OccupancyMap& occupancy = cache.observation.steps[t + f];
      // Unshifted (f = 0), the projected footprint is the step's own, corner for corner.
      Quad projected = step.corners;
      if (f > 0) {
        const Vec2 shift = heading * (s * Observation::kStepS * f);
        for (Vec2& corner : projected) corner = corner + shift;
      }
      for (size_t entry : occupancy.intersecting(projected)) {
        const std::string& token = occupancy.token(entry);
        if (occupancy.is_red_light(entry) || ignored.count(token)) continue;
        // The track's position is its polygon's centroid at t + f (its first-seen heading does
        // not enter the angle to the ego rear axle at t).
        Vec2 track = occupancy.polygon(entry).centroid();
        bool violation = is_ahead(step.rear_axle, track) ||
                         (off_single_lane && !is_behind(step.rear_axle, track));
        if (violation) return 0;
        ignored.insert(token);
      }
    }
  }
  return 1;
}

double traffic_light_compliance(const PdmGeometry& geometry, const MetricCache& cache) {
  require(cache.observation.steps.size() >= geometry.steps.size(),
          "TLC: metric cache '{}' has {} observation steps for {} states", cache.token,
          cache.observation.steps.size(), geometry.steps.size());
  for (size_t t = 0; t < geometry.steps.size(); ++t) {
    const OccupancyMap& occupancy = cache.observation.steps[t];
    for (size_t entry : occupancy.intersecting(geometry.steps[t].corners))
      if (occupancy.is_red_light(entry)) return 0;
  }
  return 1;
}

}  // namespace sgdrive
