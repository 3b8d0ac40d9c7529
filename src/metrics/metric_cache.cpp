#include "metrics/metric_cache.h"

#include "common/error.h"
#include "scene/ego_vehicle.h"
#include "scene/route.h"

namespace sgdrive {

namespace {
constexpr double kDrivableAreaRadius = 100;  // docs/reference/navsim.md §8: the ±100 m square
}

EgoStatus navsim_ego_status(const EgoStatus& logged) {
  auto f32 = [](Vec2 v) { return Vec2(as_float32(v.x), as_float32(v.y)); };
  return {logged.pose, f32(logged.velocity), f32(logged.acceleration)};
}

EgoState logged_ego_state(const EgoStatus& ego, int64_t time_us) {
  EgoState s;
  s.x = ego.pose.x, s.y = ego.pose.y, s.heading = ego.pose.heading;
  s.vx = ego.velocity.x, s.vy = ego.velocity.y;
  s.ax = ego.acceleration.x, s.ay = ego.acceleration.y;
  s.time_us = time_us;
  return s;
}

MetricCache build_metric_cache(const Scene& scene, NavsimVersion version) {
  require(scene.map != nullptr, "scene {}: the metric cache needs the scene's map", scene.metadata.token);
  // v2's 4 + 8 frame scenes suffice: the observation needs 0..4 s, the human trajectory 8 poses.
  require(int(scene.frames.size()) >= Scene::kCurrentFrame + 9, "scene {}: the metric cache needs 8 future frames, got {} frames",
          scene.metadata.token, scene.frames.size());
  const Frame& current = scene.current();
  const Map& map = *scene.map;
  PdmRoute route = pdm_route(map, current.roadblock_ids, current.ego.pose);
  MetricCache cache{current.token,
                    scene.metadata.log_name,
                    version,
                    navsim_ego_status(current.ego),
                    current.timestamp_us,
                    build_observation(scene, version),
                    DrivableAreaMap(map, ego_vehicle::footprint(current.ego.pose).center.position(), kDrivableAreaRadius),
                    RouteLaneIds{std::move(route.lanes)},
                    route.start,
                    std::move(route.centerline),
                    scene.future_trajectory(8)};
  for (int k = 0; k <= Scene::kCurrentFrame; ++k)
    cache.past_human_states.push_back(
        logged_ego_state(navsim_ego_status(scene.frames[k].ego), scene.frames[k].timestamp_us));
  if (version == NavsimVersion::v2)
    remove_initial_overlaps(cache.observation, ego_vehicle::footprint(current.ego.pose));
  return cache;
}

}  // namespace sgdrive
