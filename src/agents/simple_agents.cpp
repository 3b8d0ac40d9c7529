#include "agents/simple_agents.h"

#include <cmath>

#include "common/error.h"

namespace sgdrive {

namespace {
// navsim.md §1: TrajectorySampling(time_horizon 4 s, interval 0.5 s) = 8 poses.
constexpr int kNumPoses = 8;
constexpr double kInterval_s = 0.5;
}  // namespace

Trajectory HumanAgent::plan(const AgentInput& input) const {
  fail("scene {}: the human agent replays the log and needs the scene (privileged)", input.token);
}

Trajectory HumanAgent::plan_privileged(const Scene& scene) const {
  require(int(scene.frames.size()) >= Scene::kCurrentFrame + 1 + kNumPoses,
          "scene {}: {} frames, the human trajectory needs {} future frames", scene.metadata.token,
          scene.frames.size(), kNumPoses);
  return scene.future_trajectory(kNumPoses);
}

Trajectory ConstantVelocityAgent::plan(const AgentInput& input) const {
  const Vec2 v = input.current().velocity;
  const double speed = std::hypot(v.x, v.y);
  Trajectory t;
  t.interval_s = kInterval_s;
  for (int k = 1; k <= kNumPoses; ++k) t.poses.emplace_back(speed * kInterval_s * k, 0.0, 0.0);
  return t;
}

std::unique_ptr<Agent> make_simple_agent(const std::string& name) {
  if (name == "human") return std::make_unique<HumanAgent>();
  if (name == "constant_velocity") return std::make_unique<ConstantVelocityAgent>();
  fail("unknown agent '{}' (known: human, constant_velocity)", name);
}

}  // namespace sgdrive
