// One interface for every planner (DESIGN.md agents/). An agent sees only what NAVSIM gives it
// (docs/reference/navsim.md §1): 4 frames of ego status relative to the current pose, the driving command and the
// sensors it asked for. Agents that need more (the human replays the log, PDM-Closed reads the map
// and the true agents) declare themselves privileged and get the whole Scene and its metric cache.
#pragma once

#include <array>
#include <map>
#include <string>
#include <vector>

#include "common/error.h"
#include "metrics/metric_cache.h"
#include "scene/dataset.h"
#include "scene/scene.h"

namespace sgdrive {

// One history frame's ego status (docs/reference/navsim.md §1).
struct AgentEgoStatus {
  SE2 pose;                     // rear axle relative to the current pose (identity at t = 0)
  Vec2 velocity;                // vehicle frame, as logged
  Vec2 acceleration;            // vehicle frame, as logged
  std::array<float, 4> command{};  // one-hot: left, forward, right, unknown
};

struct AgentInput {
  std::string token;
  std::string log_name;  // not NAVSIM's: only for seeding a sampler per log (never an input)
  std::array<AgentEgoStatus, Scene::kNumHistoryFrames> ego;  // t = -1.5, -1.0, -0.5, 0 s
  std::vector<SensorData> sensors;  // per history frame; filled as the agent's sensors() asked
  const AgentEgoStatus& current() const { return ego.back(); }
};

// The non-privileged view of a scene: history frames only, the future never reaches the agent.
// Poses, velocities and accelerations are rounded to float32, as NAVSIM's AgentInput holds them
// (docs/reference/navsim.md §12).
inline AgentInput agent_input(const Scene& scene) {
  auto f32_vec = [](Vec2 v) { return Vec2(as_float32(v.x), as_float32(v.y)); };
  require(int(scene.frames.size()) > Scene::kCurrentFrame, "scene {}: {} frames, no current frame",
          scene.metadata.token, scene.frames.size());
  AgentInput input;
  input.token = scene.metadata.token;
  input.log_name = scene.metadata.log_name;
  const SE2& now = scene.current().ego.pose;
  for (int i = 0; i < Scene::kNumHistoryFrames; ++i) {
    const Frame& f = scene.frames[i];
    const SE2 pose = now.to_local(f.ego.pose);
    input.ego[i] = {SE2(as_float32(pose.x), as_float32(pose.y), as_float32(pose.heading)), f32_vec(f.ego.velocity),
                    f32_vec(f.ego.acceleration), one_hot(f.command)};
    input.sensors.push_back(f.sensors);
  }
  return input;
}

class Agent {
 public:
  virtual ~Agent() = default;
  virtual std::string name() const = 0;
  // Sensors the evaluator loads for the history frames.
  virtual SensorRequest sensors() const { return SensorRequest::none(); }
  // Privileged agents read the whole scene (future included) and its metric cache (docs/reference/navsim.md §8,
  // with PDM-Closed's reference) through plan_privileged().
  virtual bool privileged() const { return false; }
  // 8 poses at 0.5 s in the current ego frame (docs/reference/navsim.md §1). Must be thread-safe: the evaluator
  // plans many scenes at once.
  virtual Trajectory plan(const AgentInput& input) const = 0;
  virtual Trajectory plan_privileged(const Scene& scene, const MetricCache& cache) const {
    fail("agent '{}' is not privileged: it plans from AgentInput only", name());
  }
  // Counts the agent keeps over the scenes it planned (e.g. how often a text answer needed its
  // grammar), for the evaluation's summary; none by default.
  virtual std::map<std::string, double> counters() const { return {}; }
};

// The trajectory of `agent` for `scene`, through the door its privilege allows; `cache` is the
// scene's metric cache, the one it is scored with.
inline Trajectory plan_scene(const Agent& agent, const Scene& scene, const MetricCache& cache) {
  return agent.privileged() ? agent.plan_privileged(scene, cache) : agent.plan(agent_input(scene));
}

// For callers without a metric cache: agents that are not privileged.
inline Trajectory plan_scene(const Agent& agent, const Scene& scene) {
  require(!agent.privileged(), "scene {}: agent '{}' is privileged and needs the scene's metric cache",
          scene.metadata.token, agent.name());
  return agent.plan(agent_input(scene));
}

}  // namespace sgdrive
