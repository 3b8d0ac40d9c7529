// All of SGDrive's stage-1 heads over the query states (docs/reference/sgdrive.md §6) and the world part of the
// stage-1 loss (§7). Groups with 0 tokens (or without dream_world) have no head and no loss term.
#pragma once

#include <torch/torch.h>

#include <vector>

#include "model/world_model/agent_head.h"
#include "model/world_model/goal_head.h"
#include "model/world_model/loss_share.h"
#include "model/world_model/occupancy_head.h"
#include "model/world_model/world_queries.h"

namespace sgdrive::world_model {

struct WorldPredictions {
  torch::Tensor occ, occ_future;             // [B, 2, X, Y, Z]
  AgentPrediction agent, agent_future;
  torch::Tensor goal;                        // [B, 2]
};

// Ground truth of one batch; the fields of disabled groups may stay empty.
struct WorldTargets {
  torch::Tensor occ, occ_future;             // [B, X, Y, Z], 1 = occupied
  std::vector<AgentTruth> agent, agent_future;  // one per sample
  torch::Tensor goal;                        // [B, 2], metres
};

// Each term undefined when its group is disabled; `total` = occ·(L_occ(t) + L_occ(t+n)) +
// agent·(L_agent(t) + L_agent(t+n)) + goal·L_goal, the stage-1 loss without its text term.
struct WorldLoss {
  OccupancyLoss occ, occ_future;
  AgentLoss agent, agent_future;
  torch::Tensor goal, total;
};

class WorldHeadsImpl : public torch::nn::Module {
 public:
  explicit WorldHeadsImpl(const WorldModelConfig& config);
  WorldPredictions forward(const QueryStates& states);
  WorldLoss loss(const WorldPredictions& predictions, const WorldTargets& targets, torch::Generator& generator,
                 const LossShare& share = {}) const;

  // Separate weights for t and t+n (§6.1, §6.2).
  OccupancyDecoder occ{nullptr}, occ_future{nullptr};
  AgentHead agent{nullptr}, agent_future{nullptr};
  GoalHead goal{nullptr};

 private:
  WorldModelConfig config_;
};
TORCH_MODULE(WorldHeads);

}  // namespace sgdrive::world_model
