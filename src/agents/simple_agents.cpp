#include "agents/simple_agents.h"

#include <cmath>

#include "common/error.h"
#include "metrics/pdm_closed.h"

namespace sgdrive {

namespace {
// docs/reference/navsim.md §1: TrajectorySampling(time_horizon 4 s, interval 0.5 s) = 8 poses.
constexpr int kNumPoses = 8;
constexpr double kInterval_s = 0.5;
}  // namespace

Trajectory HumanAgent::plan(const AgentInput& input) const {
  fail("scene {}: the human agent replays the log and needs the scene (privileged)", input.token);
}

Trajectory HumanAgent::plan_privileged(const Scene& scene, const MetricCache&) const {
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

Trajectory PdmClosedAgent::plan(const AgentInput& input) const {
  fail("scene {}: PDM-Closed plans on the map and the true agents and needs the scene (privileged)",
       input.token);
}

Trajectory PdmClosedAgent::plan_privileged(const Scene& scene, const MetricCache& cache) const {
  // The cache's reference, built once per scene (add_pdm_closed_reference): it does not depend on
  // the NAVSIM version, PDM-Closed scores against its own forecast (§9).
  const std::vector<EgoState>& states = cache.reference_trajectory;
  require(states.size() == size_t(kPdmClosedStates), "scene {}: the metric cache holds no PDM-Closed reference",
          scene.metadata.token);
  const int stride = int(std::lround(kInterval_s / 0.1));  // the reference is at 0.1 s (§8)
  const SE2& origin = scene.current().ego.pose;
  Trajectory t;
  t.interval_s = kInterval_s;
  for (int k = 1; k <= kNumPoses; ++k) {
    const EgoState& s = states.at(size_t(k * stride));
    t.poses.push_back(origin.to_local(SE2(s.x, s.y, s.heading)));
  }
  return t;
}

std::unique_ptr<Agent> make_simple_agent(const std::string& name) {
  if (name == "human") return std::make_unique<HumanAgent>();
  if (name == "pdm_closed") return std::make_unique<PdmClosedAgent>();
  if (name == "constant_velocity") return std::make_unique<ConstantVelocityAgent>();
  fail("unknown agent '{}' (known: human, pdm_closed, constant_velocity)", name);
}

}  // namespace sgdrive
