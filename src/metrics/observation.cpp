#include "metrics/observation.h"

#include <algorithm>
#include <unordered_map>
#include <unordered_set>

#include "common/error.h"
#include "scene/route.h"

namespace sgdrive {

std::vector<WorldObject> world_objects(const Frame& frame) {
  const SE2& ego = frame.ego.pose;
  std::vector<WorldObject> objects;
  objects.reserve(frame.annotations.size());
  for (const Annotation& a : frame.annotations) {
    WorldObject o;
    o.token = a.track_token;
    o.cls = a.cls;
    o.box = {SE2(ego.apply({a.box.x, a.box.y}), wrap_angle(a.box.heading + ego.heading)), a.box.length, a.box.width};
    o.velocity = is_dynamic(a.cls) ? a.velocity.rotated(ego.heading) : Vec2{};
    objects.push_back(std::move(o));
  }
  return objects;
}

std::vector<MapId> red_lane_connectors(const Frame& frame) {
  std::vector<MapId> red;
  for (const TrafficLightStatus& light : frame.traffic_lights)
    if (light.is_red()) red.push_back(light.lane_connector_id);
  return red;
}

OccupancyMap::RedLight::RedLight(MapId id, const Ring& ring)
    : lane_connector_id(id), polygon(std::make_shared<const Geometry>(Geometry::polygon(ring))), bounds(bounds_of(ring)) {}

OccupancyMap::OccupancyMap(std::vector<WorldObject> objects, std::vector<RedLight> red_lights)
    : objects_(std::move(objects)), red_lights_(std::move(red_lights)) {
  for (const WorldObject& o : objects_) {
    tokens_.push_back(o.token);
    object_corners_.push_back(o.box.corners());
    bounds_.push_back(quad_bounds(object_corners_.back()));
  }
  for (const RedLight& light : red_lights_) {
    tokens_.push_back("red_light_" + std::to_string(light.lane_connector_id));
    bounds_.push_back(light.bounds);
  }
}

Geometry OccupancyMap::polygon(size_t i) const {
  if (is_red_light(i)) return red_lights_[i - objects_.size()].polygon->clone();
  return Geometry::quad(object_corners_[i]);
}

std::vector<size_t> OccupancyMap::intersecting(const Quad& footprint) const {
  std::vector<size_t> hits;
  const Bounds query_bounds = quad_bounds(footprint);
  Geometry query;  // for red lights: built on the first whose bounds meet the footprint's
  for (size_t i = 0; i < bounds_.size(); ++i) {
    if (!bounds_[i].intersects(query_bounds)) continue;
    if (!is_red_light(i)) {
      if (quads_intersect(object_corners_[i], footprint)) hits.push_back(i);
      continue;
    }
    if (!query) query = Geometry::quad(footprint);
    if (red_lights_[i - objects_.size()].polygon->intersects(query)) hits.push_back(i);
  }
  return hits;
}

int observation_steps(NavsimVersion version) { return version == NavsimVersion::v1 ? 51 : 41; }

namespace {

constexpr int64_t kStepUs = 100000;   // 0.1 s observation steps
constexpr int kStepsPerFrame = 5;     // 2 Hz frames
constexpr int64_t kFrameUs = kStepsPerFrame * kStepUs;

// One sighting of a track, world frame; heading unwrapped along the track.
struct Sighting {
  int64_t t_us = 0;
  double x = 0, y = 0, heading = 0, vx = 0, vy = 0;
};

struct Track {
  WorldObject first;  // class and size come from the first sighting
  std::vector<Sighting> sightings;
};

// Tracks in order of first sighting (frame, then annotation order), so the output is deterministic.
// Frame k is placed at its nominal time k * 0.5 s: logged timestamps jitter by microseconds, which
// would otherwise drop a track from the last step it was seen at.
std::vector<Track> collect_tracks(const Scene& scene, int num_frames) {
  std::vector<Track> tracks;
  std::unordered_map<std::string, size_t> track_of;
  for (int k = 0; k < num_frames; ++k) {
    const Frame& frame = scene.frames[Scene::kCurrentFrame + k];
    for (WorldObject& o : world_objects(frame)) {
      auto [it, inserted] = track_of.emplace(o.token, tracks.size());
      if (inserted) tracks.push_back({o, {}});
      Track& track = tracks[it->second];
      double heading = o.box.center.heading;
      if (!track.sightings.empty()) {
        double previous = track.sightings.back().heading;
        heading = previous + wrap_angle(heading - previous);  // numpy.unwrap
      }
      track.sightings.push_back({k * kFrameUs, o.box.center.x, o.box.center.y, heading, o.velocity.x, o.velocity.y});
    }
  }
  return tracks;
}

WorldObject at(const Track& track, const Sighting& s) {
  WorldObject o = track.first;
  o.box.center = SE2(s.x, s.y, wrap_angle(s.heading));
  o.velocity = Vec2(s.vx, s.vy);
  return o;
}

// The track's state at time t by linear interpolation; false outside [first, last sighting].
bool interpolate(const Track& track, int64_t t_us, WorldObject& out) {
  const auto& s = track.sightings;
  if (t_us < s.front().t_us || t_us > s.back().t_us) return false;
  size_t k = 0;
  while (k + 1 < s.size() && s[k + 1].t_us < t_us) ++k;
  if (k + 1 == s.size()) {
    out = at(track, s[k]);
    return true;
  }
  const Sighting &a = s[k], &b = s[k + 1];
  double w = double(t_us - a.t_us) / double(b.t_us - a.t_us);
  auto lerp = [w](double u, double v) { return u + w * (v - u); };
  out = at(track, {t_us, lerp(a.x, b.x), lerp(a.y, b.y), lerp(a.heading, b.heading), lerp(a.vx, b.vx), lerp(a.vy, b.vy)});
  return true;
}

// Red-light polygons per frame: on-route lane connectors (uncorrected route) whose light is red.
std::vector<std::vector<OccupancyMap::RedLight>> red_lights_per_frame(const Scene& scene, int num_frames) {
  const Map& map = *scene.map;
  std::unordered_set<MapId> on_route;
  for (const LaneGraphNode& node : route_lanes(map, route_blocks(map, scene.current().roadblock_ids)))
    if (node.is_connector) on_route.insert(node.id);
  std::vector<std::vector<OccupancyMap::RedLight>> per_frame(num_frames);
  std::unordered_map<MapId, OccupancyMap::RedLight> light_of;  // one polygon per connector
  for (int k = 0; k < num_frames; ++k)
    for (MapId id : red_lane_connectors(scene.frames[Scene::kCurrentFrame + k])) {
      if (!on_route.count(id)) continue;
      auto it = light_of.find(id);
      if (it == light_of.end()) it = light_of.emplace(id, OccupancyMap::RedLight(id, map.lane_connector(id)->polygon)).first;
      per_frame[k].push_back(it->second);
    }
  return per_frame;
}

}  // namespace

Observation build_observation(const Scene& scene, NavsimVersion version) {
  const int num_steps = observation_steps(version);
  const int num_frames = (num_steps - 1) / kStepsPerFrame + 1;
  require(int(scene.frames.size()) >= Scene::kCurrentFrame + num_frames,
          "scene {}: the observation needs {} frames from the current one, the scene has {} frames",
          scene.metadata.token, num_frames, scene.frames.size());
  require(version == NavsimVersion::v1 || scene.map != nullptr, "scene {}: red lights need the map", scene.metadata.token);
  std::vector<Track> tracks = collect_tracks(scene, num_frames);
  std::vector<std::vector<OccupancyMap::RedLight>> red_lights;
  if (version == NavsimVersion::v2) red_lights = red_lights_per_frame(scene, num_frames);

  Observation observation;
  for (int i = 0; i < num_steps; ++i) {
    std::vector<WorldObject> objects;
    for (const Track& track : tracks) {
      WorldObject o;
      if (track.sightings.size() == 1)
        objects.push_back(track.first);  // seen once: held unchanged over the whole horizon
      else if (interpolate(track, i * kStepUs, o))
        objects.push_back(std::move(o));
    }
    std::vector<OccupancyMap::RedLight> lights;
    if (!red_lights.empty()) lights = red_lights[i / kStepsPerFrame];
    observation.steps.emplace_back(std::move(objects), std::move(lights));
  }
  return observation;
}

void remove_initial_overlaps(Observation& observation, const OrientedBox& initial_ego_box) {
  if (observation.steps.empty()) return;
  const OccupancyMap& first = observation.steps.front();
  std::unordered_set<std::string> removed;
  for (size_t i : first.intersecting(initial_ego_box.corners()))
    if (!first.is_red_light(i)) removed.insert(first.token(i));
  if (removed.empty()) return;
  for (OccupancyMap& step : observation.steps) {
    std::vector<WorldObject> kept;
    for (const WorldObject& o : step.objects())
      if (!removed.count(o.token)) kept.push_back(o);
    step = OccupancyMap(std::move(kept), step.red_lights());
  }
}

}  // namespace sgdrive
