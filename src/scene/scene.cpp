#include "scene/scene.h"

#include "common/error.h"

namespace sgdrive {

Trajectory Scene::future_trajectory(int num_poses) const {
  require(num_poses <= kNumFutureFrames, "scene {}: {} future poses asked, {} available", metadata.token,
          num_poses, kNumFutureFrames);
  const SE2& origin = current().ego.pose;
  Trajectory t;
  for (int k = 1; k <= num_poses; ++k) t.poses.push_back(origin.to_local(frames.at(kCurrentFrame + k).ego.pose));
  return t;
}

Trajectory Scene::history_trajectory() const {
  const SE2& origin = current().ego.pose;
  Trajectory t;
  for (int k = 0; k <= kCurrentFrame; ++k) t.poses.push_back(origin.to_local(frames.at(k).ego.pose));
  return t;
}

std::vector<SceneMetadata> scene_windows(const Log& log, const std::string& split, int frame_interval,
                                         bool require_route) {
  std::vector<SceneMetadata> out;
  int n = static_cast<int>(log.frames.size());
  int step = frame_interval > 0 ? frame_interval : Scene::kNumFrames;
  for (int first = 0; first + Scene::kNumFrames <= n; first += step) {
    const Frame& current = log.frames[first + Scene::kCurrentFrame];
    if (require_route && current.roadblock_ids.empty()) continue;
    out.push_back({current.token, log.name, log.map_name, split, first});
  }
  return out;
}

}  // namespace sgdrive
