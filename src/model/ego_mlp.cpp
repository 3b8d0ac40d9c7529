#include "model/ego_mlp.h"

#include "common/error.h"

namespace sgdrive {

namespace nn = torch::nn;

void read_config(ConfigReader& reader, EgoMlpConfig& config) {
  reader.get("hidden_dim", config.hidden_dim, 1, 65536);
  reader.get("num_poses", config.num_poses, 1, 64);
  reader.finish();
}

EgoMlpImpl::EgoMlpImpl(const EgoMlpConfig& c) : config(c) {
  const int64_t h = c.hidden_dim;
  mlp = register_module("mlp", nn::Sequential(nn::Linear(kEgoStatusFeatures, h), nn::ReLU(), nn::Linear(h, h),
                                              nn::ReLU(), nn::Linear(h, h), nn::ReLU(),
                                              nn::Linear(h, int64_t(c.num_poses) * 3)));
}

torch::Tensor EgoMlpImpl::forward(const torch::Tensor& ego_status) {
  require(ego_status.dim() == 2 && ego_status.size(1) == kEgoStatusFeatures,
          "ego MLP: input must be [B, {}]", kEgoStatusFeatures);
  return mlp->forward(ego_status).view({ego_status.size(0), config.num_poses, 3});
}

torch::Tensor ego_mlp_loss(const torch::Tensor& prediction, const torch::Tensor& target) {
  require(prediction.dim() == 3 && prediction.size(2) == 3 && target.sizes() == prediction.sizes(),
          "ego MLP loss: prediction and target must both be [B, P, 3]");
  return nn::functional::l1_loss(prediction, target);
}

}  // namespace sgdrive
