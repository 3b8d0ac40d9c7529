// NAVSIM's Ego Status MLP baseline as an agent (docs/reference/navsim.md §1, §10), torch-free for
// the CLI and the evaluator.
//
//   load_ego_mlp_agent(RUN)->plan(input)          →  8 poses from the current ego status only
#pragma once

#include <memory>
#include <string>

#include "agents/agent.h"

namespace sgdrive {

// The agent of a run's latest checkpoint (its config.json gives the network's shape).
std::unique_ptr<Agent> load_ego_mlp_agent(const std::string& run_dir);

}  // namespace sgdrive
