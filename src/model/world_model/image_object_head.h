// The vision pretraining of the tiny preset (features/image_objects.h; not in the paper): a linear
// read-out of each visual token — the projector's output, what the world-query encoder and the LLM
// see — into the class and ego-frame centre of the agent in its image cell. Linear on purpose: the
// tower and projector must make "which agent, where" explicit in the tokens themselves.
#pragma once

#include <torch/torch.h>

#include "model/world_model/loss_share.h"

namespace sgdrive::world_model {

struct ImageObjectPrediction {
  torch::Tensor logits;   // [N, T, 4]: vehicle, pedestrian, bicycle, no object
  torch::Tensor centres;  // [N, T, 2] metres, ego frame
};

class ImageObjectHeadImpl : public torch::nn::Module {
 public:
  static constexpr double kCentreScaleM = 10;  // the centre outputs are in units of 10 m

  explicit ImageObjectHeadImpl(int64_t hidden);
  ImageObjectPrediction forward(const torch::Tensor& tokens);  // tokens [N, T, hidden]

  torch::nn::Linear linear{nullptr};
};
TORCH_MODULE(ImageObjectHead);

struct ImageObjectLoss {
  torch::Tensor ce, l1, total;  // total = ce + l1
};

// labels int64 [N, T] in {0, 1, 2, 3 = no object}, centres [N, T, 2] metres. CE over every cell
// with class weights [1, 1, 1, no_object_weight] as a weighted mean (few cells hold an agent);
// L1 of the centres in units of kCentreScaleM, summed over x, y and averaged over the object
// cells (0 when there are none). `share`: loss_share.h.
ImageObjectLoss image_object_loss(const ImageObjectPrediction& prediction, const torch::Tensor& labels,
                                  const torch::Tensor& centres, double no_object_weight, const LossShare& share = {});

}  // namespace sgdrive::world_model
