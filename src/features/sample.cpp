#include "features/sample.h"

#include <cmath>

#include "common/error.h"
#include "features/goal_target.h"

namespace sgdrive {
namespace {

constexpr int kFramesPerFutureIndex = 2;  // §6.2: the dataset builder steps 2 NAVSIM frames per index
constexpr int kNumFuturePoses = 8;        // §2.6: 8 waypoints over 4 s

const LidarPointCloud& lidar_of(const Scene& scene, int frame) {
  const auto& lidar = scene.frames.at(frame).sensors.lidar;
  require(lidar.has_value(), "scene {}: frame {} has no LiDAR (the occupancy target needs it)", scene.metadata.token,
          frame);
  return *lidar;
}

void require_finite(const Scene& scene, const Trajectory& t, const char* what) {
  for (size_t k = 0; k < t.poses.size(); ++k) {
    const SE2& p = t.poses[k];
    require(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.heading),
            "scene {}: {} pose {} is not finite ({}, {}, {})", scene.metadata.token, what, k, p.x, p.y, p.heading);
  }
}

// The GT path (origin first) expressed in `frame`'s ego frame, for the agent trajectory filter.
std::vector<Vec2> path_in_frame(const Scene& scene, const Trajectory& future, int frame) {
  SE2 frame_from_current = scene.current().ego.pose.to_local(scene.frames[frame].ego.pose).inverse();
  std::vector<Vec2> path{frame_from_current.apply({0, 0})};
  for (const SE2& p : future.poses) path.push_back(frame_from_current.apply(p.position()));
  return path;
}

}  // namespace

void read_config(ConfigReader& reader, FeatureConfig& config) {
  reader.get("num_frames", config.num_frames, 1, Scene::kNumHistoryFrames);
  reader.get("camera", config.camera);
  reader.section("queries", config.queries);
  reader.get("future_idx", config.future_idx, 1, Scene::kNumFutureFrames / kFramesPerFutureIndex);
  reader.section("occupancy", config.occupancy);
  reader.section("agents", config.agents);
  reader.get("future_cloud_in_current_frame", config.future_cloud_in_current_frame);
  reader.finish();
}

int future_frame_index(const FeatureConfig& config) {
  int frame = Scene::kCurrentFrame + kFramesPerFutureIndex * config.future_idx;
  require(config.future_idx >= 1 && frame < Scene::kNumFrames,
          "future_idx = {} points at scene frame {}, outside the window's future frames {}..{}", config.future_idx,
          frame, Scene::kCurrentFrame + 1, Scene::kNumFrames - 1);
  return frame;
}

WorldSample world_inputs(const Scene& scene, const FeatureConfig& config) {
  require(scene.frames.size() >= static_cast<size_t>(Scene::kNumHistoryFrames), "scene {}: {} frames, expected at least {}",
          scene.metadata.token, scene.frames.size(), Scene::kNumHistoryFrames);
  require(config.num_frames >= 1 && config.num_frames <= Scene::kNumHistoryFrames,
          "num_frames = {} is outside [1, {}]", config.num_frames, Scene::kNumHistoryFrames);
  WorldSample s;
  s.token = scene.metadata.token;
  for (int k = Scene::kNumHistoryFrames - config.num_frames; k < Scene::kNumHistoryFrames; ++k) {
    const CameraImage* cam = scene.frames[k].sensors.camera(config.camera);
    require(cam != nullptr, "scene {}: frame {} has no camera '{}'", scene.metadata.token, k, config.camera);
    s.images.push_back(cam->image);
  }
  s.ego = world_ego_vector(scene);
  s.status = planner_status_vector(scene);
  s.history = history_vector(scene);
  require_finite(scene, scene.history_trajectory(), "history");
  s.conversation = trajectory_conversation(scene.history_trajectory(), scene.current().command, config.num_frames,
                                           config.queries, nullptr);
  return s;
}

WorldSample build_world_sample(const Scene& scene, const FeatureConfig& config) {
  require(scene.frames.size() == static_cast<size_t>(Scene::kNumFrames), "scene {}: {} frames, expected {}",
          scene.metadata.token, scene.frames.size(), Scene::kNumFrames);
  const int future_frame = future_frame_index(config);
  const QueryCounts& q = config.queries;
  const Frame& now = scene.current();

  WorldSample s = world_inputs(scene, config);
  s.future = scene.future_trajectory(kNumFuturePoses);
  require_finite(scene, s.future, "future");
  s.future_normalized = normalize_trajectory(s.future);
  s.conversation.push_back({"assistant", trajectory_answer(s.future)});
  s.goal = goal_target(s.future);
  s.qa = now.qa;

  if (q.occ > 0) {
    s.occupancy = occupancy_target(lidar_of(scene, Scene::kCurrentFrame), SE2(), s.future, config.occupancy);
    if (q.dream_world) {
      SE2 current_from_future = config.future_cloud_in_current_frame
                                    ? now.ego.pose.to_local(scene.frames[future_frame].ego.pose)
                                    : SE2();
      s.occupancy_future =
          occupancy_target(lidar_of(scene, future_frame), current_from_future, s.future, config.occupancy);
    }
  }
  if (q.agent > 0) {
    s.agents = safety_critical_agents(now, path_in_frame(scene, s.future, Scene::kCurrentFrame), config.agents, q.agent);
    if (q.dream_world)
      s.agents_future = safety_critical_agents(scene.frames[future_frame], path_in_frame(scene, s.future, future_frame),
                                               config.agents, q.agent);
  }
  return s;
}

Scene load_world_sample_scene(const Dataset& dataset, const std::string& token, const FeatureConfig& config) {
  SensorRequest cameras{{config.camera}, false, {}};
  for (int k = Scene::kNumHistoryFrames - config.num_frames; k < Scene::kNumHistoryFrames; ++k)
    cameras.frames.push_back(k);
  Scene scene = dataset.scene(token, cameras);
  if (config.queries.occ == 0) return scene;
  std::vector<int> lidar_frames{Scene::kCurrentFrame};
  if (config.queries.dream_world) lidar_frames.push_back(future_frame_index(config));
  Scene with_lidar = dataset.scene(token, SensorRequest{{}, true, lidar_frames});
  for (int k : lidar_frames) scene.frames[k].sensors.lidar = std::move(with_lidar.frames[k].sensors.lidar);
  return scene;
}

}  // namespace sgdrive
