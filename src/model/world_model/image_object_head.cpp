#include "model/world_model/image_object_head.h"

#include "common/error.h"
#include "features/agent_targets.h"

namespace sgdrive::world_model {

ImageObjectHeadImpl::ImageObjectHeadImpl(int64_t hidden) {
  linear = register_module("linear", torch::nn::Linear(hidden, kAgentNoObject + 1 + 2));
}

ImageObjectPrediction ImageObjectHeadImpl::forward(const torch::Tensor& tokens) {
  const torch::Tensor out = linear->forward(tokens);
  return {out.narrow(-1, 0, kAgentNoObject + 1), out.narrow(-1, kAgentNoObject + 1, 2) * kCentreScaleM};
}

ImageObjectLoss image_object_loss(const ImageObjectPrediction& p, const torch::Tensor& labels,
                                  const torch::Tensor& centres, double no_object_weight, const LossShare& share) {
  require(p.logits.dim() == 3 && labels.sizes() == p.logits.sizes().slice(0, 2) &&
              centres.sizes() == p.centres.sizes(),
          "image object loss: labels must be [N, T] and centres [N, T, 2] like the prediction");
  torch::Tensor weight = torch::ones({kAgentNoObject + 1}, p.logits.options());
  weight[kAgentNoObject] = no_object_weight;
  ImageObjectLoss loss;
  loss.ce = shared_cross_entropy(p.logits.reshape({-1, kAgentNoObject + 1}), labels.reshape({-1}), weight, share);
  const torch::Tensor object = (labels != kAgentNoObject).unsqueeze(-1).to(p.centres.dtype());
  const torch::Tensor error = (p.centres - centres).abs() * object / ImageObjectHeadImpl::kCentreScaleM;
  loss.l1 = share.divide(error.sum(), std::max(share.whole(object.sum().item<double>()), 1.0));
  loss.total = loss.ce + loss.l1;
  return loss;
}

}  // namespace sgdrive::world_model
