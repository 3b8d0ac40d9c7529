// NAVSIM's EgoStatusMLP baseline (docs/reference/navsim.md §10; navsim/agents/ego_status_mlp_agent.py): the
// current frame's ego status only — velocity (2), acceleration (2), driving command one-hot (4) —
// through Linear(8, h) ReLU Linear(h, h) ReLU Linear(h, h) ReLU Linear(h, poses·3), read as the
// future poses (x, y, heading) in the current ego frame. NAVSIM normalises neither the input nor
// the output, and neither do we.
#pragma once

#include <torch/torch.h>

#include "common/config.h"

namespace sgdrive {

struct EgoMlpConfig {
  int hidden_dim = 512;  // NAVSIM's hidden_layer_dim
  int num_poses = 8;     // 4 s at 0.5 s (docs/reference/navsim.md §1)
};
void read_config(ConfigReader& reader, EgoMlpConfig& config);

constexpr int kEgoStatusFeatures = 8;  // vx, vy, ax, ay, command one-hot ×4

class EgoMlpImpl : public torch::nn::Module {
 public:
  explicit EgoMlpImpl(const EgoMlpConfig& config);
  // ego status [B, 8] → poses [B, num_poses, 3].
  torch::Tensor forward(const torch::Tensor& ego_status);

  EgoMlpConfig config;
  torch::nn::Sequential mlp{nullptr};
};
TORCH_MODULE(EgoMlp);

// NAVSIM's loss: L1 mean over batch, poses and (x, y, heading); prediction and target [B, P, 3].
torch::Tensor ego_mlp_loss(const torch::Tensor& prediction, const torch::Tensor& target);

}  // namespace sgdrive
