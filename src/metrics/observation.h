// The scorer's view of the other road users (docs/reference/navsim.md §8): a Scene's annotation boxes in the world
// frame, and the ground-truth observation — per 0.1 s step the interpolated object boxes (plus, for
// NAVSIM v2, red-light lane-connector polygons) with a spatial index for collision queries.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "geometry/box.h"
#include "geometry/convex_intersection.h"
#include "geometry/geos.h"
#include "scene/frame.h"
#include "scene/scene.h"

namespace sgdrive {

// v1 scores 0..5 s (51 steps), v2 0..4 s (41 steps) and adds red lights (docs/reference/navsim.md §8, §12).
enum class NavsimVersion { v1, v2 };

// An annotation in the world frame ("Scene -> nuPlan objects", docs/reference/navsim.md §8).
struct WorldObject {
  std::string token;  // track token: the object's identity across frames
  AgentClass cls = AgentClass::vehicle;
  OrientedBox box;
  Vec2 velocity;      // world frame; zero for static classes
};

// The frame's annotations in the world frame: centre = ego xy + R(h)·(x, y), heading = wrap(yaw + h),
// agents' velocity rotated by h, static classes' velocity zero.
std::vector<WorldObject> world_objects(const Frame& frame);

// Lane connectors whose light is red in this frame; every other status counts as green (§8).
std::vector<MapId> red_lane_connectors(const Frame& frame);

// One step's occupancy map (docs/reference/navsim.md §4): tokens with polygons, objects first, then red lights.
class OccupancyMap {
 public:
  // A red light: its lane connector's polygon, built once and shared by every step (and every
  // copy of the step) that shows the light red.
  struct RedLight {
    RedLight(MapId lane_connector_id, const Ring& polygon);
    MapId lane_connector_id = kNoId;
    std::shared_ptr<const Geometry> polygon;
    Bounds bounds;
  };

  OccupancyMap(std::vector<WorldObject> objects, std::vector<RedLight> red_lights);

  const std::vector<WorldObject>& objects() const { return objects_; }
  const std::vector<RedLight>& red_lights() const { return red_lights_; }
  size_t size() const { return tokens_.size(); }
  // Entry i: an object for i < objects().size(), else red light i - objects().size().
  const std::string& token(size_t i) const { return tokens_[i]; }  // "red_light_<id>" for lights
  bool is_red_light(size_t i) const { return i >= objects_.size(); }
  // Entry i's polygon, built on each call: the metrics need it only for contacts, which are rare.
  Geometry polygon(size_t i) const;
  const Quad& corners(size_t i) const { return object_corners_.at(i); }  // an object's box (FL, RL, RR, FR)
  const Bounds& bounds(size_t i) const { return bounds_[i]; }
  // Entries whose polygon intersects the quadrilateral `footprint` (an ego box's corners, FL, RL,
  // RR, FR; touching counts, docs/reference/navsim.md §12), ascending, as GEOS decides. Boxes are tested by
  // separating axes (convex_intersection.h); GEOS polygons are built only where that cannot
  // decide and for red lights whose bounds meet the footprint's.
  std::vector<size_t> intersecting(const Quad& footprint) const;

 private:
  std::vector<WorldObject> objects_;
  std::vector<RedLight> red_lights_;
  std::vector<std::string> tokens_;
  std::vector<Quad> object_corners_;
  std::vector<Bounds> bounds_;  // of every entry's polygon; a few dozen per step: scanned, not indexed
};

struct Observation {
  static constexpr double kStepS = 0.1;
  std::vector<OccupancyMap> steps;  // step i at i * kStepS after the current frame
};

// Number of 0.1 s steps of the observation: 51 (v1) or 41 (v2).
int observation_steps(NavsimVersion version);

// The ground-truth observation of `scene` (docs/reference/navsim.md §8): frames 0..10 (v1) / 0..8 (v2) after the
// current one, per track linear interpolation of (x, y, unwrapped heading, vx, vy) at 0.1 s within
// [first, last sighting]; a track seen once is held at every step; size from the first sighting.
// v2 adds the polygons of the route's lane connectors (uncorrected route, route.h) whose light
// is red, each 2 Hz status held for 5 steps.
Observation build_observation(const Scene& scene, NavsimVersion version);

// NAVSIM v2's log-replay policy (docs/reference/navsim.md §6): every object whose box at step 0 intersects the
// initial ego footprint (touching counts) is removed from all steps; red lights stay.
void remove_initial_overlaps(Observation& observation, const OrientedBox& initial_ego_box);

}  // namespace sgdrive
