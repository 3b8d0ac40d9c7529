// The agent head of SGDrive's agent queries (docs/reference/sgdrive.md §6.2): one 7-d box and a 4-way class
// (vehicle, pedestrian, bicycle, no object) per agent token, the Hungarian matching of predictions
// to the safety-critical ground-truth boxes, and the CE + L1 loss. One instance for t, another for t+n.
#pragma once

#include <torch/torch.h>

#include <utility>
#include <vector>

#include "features/agent_targets.h"
#include "model/world_model/loss_share.h"
#include "model/world_model/world_model_config.h"

namespace sgdrive::world_model {

struct AgentPrediction {
  torch::Tensor logits;  // [B, Q, 4]
  torch::Tensor boxes;   // [B, Q, 7]: x, y, z, length, width, height, yaw
};

class AgentHeadImpl : public torch::nn::Module {
 public:
  AgentHeadImpl(int64_t hidden, const AgentHeadConfig& config, double linear_init_std = kReleasedLinearStd);
  // tokens [B, Q, d] → per token a box and class logits. The box is squashed (§6.2):
  // x = (tanh + 1) / 2 · x_max ∈ (0, x_max), y = tanh · y_max, yaw = tanh · π; z, l, w, h linear.
  // With `references` [B, Q, 2] (query selection) the centre is instead reference + tanh ·
  // reference_offset_m per axis.
  AgentPrediction forward(const torch::Tensor& tokens, const torch::Tensor& references = {});

  torch::nn::Sequential state_mlp{nullptr}, class_mlp{nullptr};

 private:
  torch::Tensor centre(const torch::Tensor& raw, const torch::Tensor& references) const;  // → x, y [B, Q, 2]

  AgentHeadConfig config_;
};
TORCH_MODULE(AgentHead);

// One sample's ground truth: labels int64 [n] in {0, 1, 2}, boxes float [n, 7]; n may be 0.
struct AgentTruth {
  torch::Tensor labels, boxes;
};
AgentTruth agent_truth(const std::vector<AgentTarget>& targets);

// §6.2 matching for one sample: cost[q][g] = match_class_weight · (−log softmax over the 3 real
// classes of logits[q] — all 4 with match_no_object — at label g) + match_xy_weight · (|Δx| + |Δy|) of the centres, minimised by
// linear_sum_assignment (on a CPU copy). logits [Q, 4], boxes [Q, 7] → (query, truth) pairs sorted
// by query; every truth is matched when n ≤ Q.
std::vector<std::pair<int, int>> match_agents(const torch::Tensor& logits, const torch::Tensor& boxes,
                                              const AgentTruth& truth, const AgentLossConfig& config);

struct AgentLoss {
  torch::Tensor ce, l1, total;
};

// §6.2 loss over a batch (one AgentTruth per sample). CE over all B·Q predictions with class
// weights [1, 1, 1, no_object_weight], as a weighted mean: matched predictions take their truth's
// class, the rest no-object. L1: the sum over matched pairs of |Δ| over all 7 dimensions (no angle
// wrapping), divided by the batch's number of truths clamped to ≥ 1. `share`: loss_share.h.
AgentLoss agent_loss(const AgentPrediction& prediction, const std::vector<AgentTruth>& truths,
                     const AgentLossConfig& config, const LossShare& share = {});

}  // namespace sgdrive::world_model
