// Reference agents without learning (docs/reference/navsim.md §10): the logged human trajectory and PDM-Closed
// (both privileged) and NAVSIM's constant-velocity agent.
#pragma once

#include <memory>
#include <string>

#include "agents/agent.h"

namespace sgdrive {

// Replays the log's future: the scene's 8 future rear-axle poses. Privileged by construction.
class HumanAgent : public Agent {
 public:
  std::string name() const override { return "human"; }
  bool privileged() const override { return true; }
  Trajectory plan(const AgentInput& input) const override;  // Error: needs the scene
  Trajectory plan_privileged(const Scene& scene, const MetricCache& cache) const override;
};

// NAVSIM's ConstantVelocityAgent: straight ahead along the current heading at the current speed
// |v| (vx and vy combined), poses at (|v|·0.5·k, 0, 0), k = 1..8.
class ConstantVelocityAgent : public Agent {
 public:
  std::string name() const override { return "constant_velocity"; }
  Trajectory plan(const AgentInput& input) const override;
};

// NAVSIM's PDMClosedAgent (docs/reference/navsim.md §9): the metric cache's PDM-Closed reference trajectory
// (add_pdm_closed_reference must have filled it; an Error otherwise), sampled at its 0.5 s states
// (indices 5, 10, ..., 40 of 0.1 s) in the current ego frame.
// Privileged: it reads the map (route centerline, drivable area) and the current annotations of
// every object, which AgentInput does not carry. Its EP against itself is 1 by construction.
class PdmClosedAgent : public Agent {
 public:
  std::string name() const override { return "pdm_closed"; }
  bool privileged() const override { return true; }
  Trajectory plan(const AgentInput& input) const override;  // Error: needs the scene
  Trajectory plan_privileged(const Scene& scene, const MetricCache& cache) const override;
};

// "human", "pdm_closed" or "constant_velocity"; anything else is an Error listing the known names.
std::unique_ptr<Agent> make_simple_agent(const std::string& name);

}  // namespace sgdrive
