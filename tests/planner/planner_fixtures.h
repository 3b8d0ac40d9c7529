// Small planner configs and random conditioning for the planner tests.
#pragma once

#include <torch/torch.h>

#include "model/planner/sgdrive_planner.h"

namespace sgdrive::planner::testing {

// A planner small enough for a test: width 32, 2 heads, `layers` blocks, cond_dim 16.
inline PlannerConfig test_config(int layers = 4) {
  PlannerConfig c;
  c.name = "test";
  c.width = 32;
  c.heads = 2;
  c.layers = layers;
  c.cond_dim = 16;
  c.mlp_hidden = 32;
  c.output_dim = 32;
  c.timestep_channels = 16;
  return c;
}

// Random query states (5, 3, 1, 5, 3 tokens for occ … agent_future), status and history.
inline PlannerInputs random_inputs(const PlannerConfig& c, int64_t batch, uint64_t seed) {
  torch::manual_seed(seed);
  const int64_t tokens[] = {5, 3, 1, 5, 3};
  PlannerInputs in;
  for (int g = 0; g < world_model::kQueryGroups; ++g) in.states.groups[g] = torch::randn({batch, tokens[g], c.cond_dim});
  in.status = torch::randn({batch, c.status_dim});
  in.history = torch::randn({batch, c.history_dim});
  return in;
}

}  // namespace sgdrive::planner::testing
