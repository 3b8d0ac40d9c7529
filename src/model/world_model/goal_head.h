// The goal head of SGDrive's goal query (docs/reference/sgdrive.md §6.3): the (x, y) of the t+4 s waypoint from the
// single goal-token state, with an L1 loss in metres. There is no future goal head.
#pragma once

#include <torch/torch.h>

#include "model/world_model/world_model_config.h"

namespace sgdrive::world_model {

// `stages` × [`linears_per_stage` × (Linear d→d, ReLU), LayerNorm(d)], then Linear(d → 2); about
// 37.8 M parameters at d = 1536 (§6.3 [E]); the output times output_scale_m.
class GoalHeadImpl : public torch::nn::Module {
 public:
  GoalHeadImpl(int64_t hidden, const GoalHeadConfig& config, double linear_init_std = kReleasedLinearStd);
  // token [B, d] (or [B, 1, d]) → goal [B, 2].
  torch::Tensor forward(const torch::Tensor& token);

  torch::nn::Sequential mlp{nullptr};

 private:
  double output_scale_;
};
TORCH_MODULE(GoalHead);

// L1 mean over the batch and the two coordinates; prediction and target [B, 2].
torch::Tensor goal_loss(const torch::Tensor& prediction, const torch::Tensor& target);

}  // namespace sgdrive::world_model
