#include "simworld/filter.h"

#include <algorithm>

#include "scene/scene.h"

namespace sgdrive {

void read_config(ConfigReader& r, SceneFilterConfig& c) {
  r.get("enabled", c.enabled);
  r.get("min_future_displacement_m", c.min_future_displacement_m, 0.0, 100.0);
  r.get("constant_velocity_fde_m", c.constant_velocity_fde_m, 0.0, 100.0);
  r.finish();
}

std::string trivial_scene_reason(const Log& log, int first_frame, const SceneFilterConfig& config) {
  if (!config.enabled) return "";
  constexpr int kPoses = 8;       // the 4 s trajectory (docs/reference/navsim.md §1)
  constexpr double kInterval = 0.5;
  const Frame& current = log.frames.at(first_frame + Scene::kCurrentFrame);
  const SE2& origin = current.ego.pose;
  double max_displacement = 0;
  for (int k = 1; k <= kPoses; ++k)
    max_displacement = std::max(
        max_displacement, origin.to_local(log.frames.at(first_frame + Scene::kCurrentFrame + k).ego.pose.position()).norm());
  if (max_displacement < config.min_future_displacement_m) return "stationary";

  // Constant velocity in the ego frame: the current (vx, vy) held for 4 s.
  Vec2 extrapolated = current.ego.velocity * (kPoses * kInterval);
  Vec2 logged = origin.to_local(log.frames.at(first_frame + Scene::kCurrentFrame + kPoses).ego.pose.position());
  if (current.command == DrivingCommand::forward && distance(extrapolated, logged) < config.constant_velocity_fde_m)
    return "constant_velocity";
  return "";
}

}  // namespace sgdrive
