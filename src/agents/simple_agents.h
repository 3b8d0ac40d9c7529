// Reference agents without learning (navsim.md §10): the logged human trajectory (privileged) and
// NAVSIM's constant-velocity agent.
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
  Trajectory plan_privileged(const Scene& scene) const override;
};

// NAVSIM's ConstantVelocityAgent: straight ahead along the current heading at the current speed
// |v| (vx and vy combined), poses at (|v|·0.5·k, 0, 0), k = 1..8.
class ConstantVelocityAgent : public Agent {
 public:
  std::string name() const override { return "constant_velocity"; }
  Trajectory plan(const AgentInput& input) const override;
};

// "human" or "constant_velocity"; anything else is an Error listing the known names.
std::unique_ptr<Agent> make_simple_agent(const std::string& name);

}  // namespace sgdrive
