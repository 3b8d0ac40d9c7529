#include "model/world_model/goal_head.h"

#include "common/error.h"
#include "model/world_model/world_queries.h"

namespace sgdrive::world_model {

namespace nn = torch::nn;

GoalHeadImpl::GoalHeadImpl(int64_t d, const GoalHeadConfig& c, double linear_init_std) : output_scale_(c.output_scale_m) {
  mlp = register_module("mlp", nn::Sequential());
  for (int s = 0; s < c.stages; ++s) {
    for (int i = 0; i < c.linears_per_stage; ++i) {
      mlp->push_back(nn::Linear(d, d));
      mlp->push_back(nn::ReLU());
    }
    mlp->push_back(nn::LayerNorm(nn::LayerNormOptions({d})));
  }
  mlp->push_back(nn::Linear(d, 2));
  init_world_weights(*this, linear_init_std);
}

torch::Tensor GoalHeadImpl::forward(const torch::Tensor& token) {
  return output_scale_ * mlp->forward(token.dim() == 3 ? token.squeeze(1) : token);
}

torch::Tensor goal_loss(const torch::Tensor& prediction, const torch::Tensor& target) {
  require(prediction.dim() == 2 && prediction.size(1) == 2 && target.sizes() == prediction.sizes(),
          "goal loss: prediction and target must both be [B, 2]");
  return torch::nn::functional::l1_loss(prediction, target.to(prediction.options()));
}

}  // namespace sgdrive::world_model
