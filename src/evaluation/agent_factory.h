// Every agent `sgdrive evaluate`, `plan` and the demo can run, by name: the torch-free ones of
// agents/ (human, constant_velocity, pdm_closed), the learned ones from their run folder (ego_mlp,
// sgdrive, sgdrive_text; train/), and a file of the user's trajectories.
#pragma once

#include <memory>
#include <string>

#include "agents/agent.h"

namespace sgdrive {

// How the learned agents decode (learned_agents/sgdrive_agent.h): the sgdrive agent's noise seed and the
// text agent's decoding.
struct AgentOptions {
  std::string noise = "per-scene";     // per-scene | per-log
  std::string text_decoding = "free";  // free | constrained
};

// `checkpoint`: the run of a learned agent (none for the others). An option meant for another
// agent, a missing or extra checkpoint, or an unknown name is an Error.
std::unique_ptr<Agent> make_agent(const std::string& name, const std::string& checkpoint,
                                  const AgentOptions& options = {});

// As make_agent, and "trajectories": the user's file (agents/trajectory_file_agent.h).
std::unique_ptr<Agent> make_evaluated_agent(const std::string& name, const std::string& checkpoint,
                                            const AgentOptions& options, const std::string& trajectories);

}  // namespace sgdrive
