// The exponential moving average of a model's weights (docs/reference/sgdrive.md §9.3: the planner's EMA
// callback, decay 0.999): after every optimiser update  avg ← decay·avg + (1 − decay)·w.
// Buffers are copied, not averaged. A checkpoint stores it as ema.safetensors beside
// model.safetensors, so a resumed run continues the same average; inference reads it instead of
// the raw weights when it is there (load_inference_weights).
#pragma once

#include <torch/torch.h>

#include <map>
#include <string>

namespace sgdrive {

class WeightAverage {
 public:
  WeightAverage(const torch::nn::Module& model, double decay);

  void update(const torch::nn::Module& model);
  // The average into `model` (what inference should run).
  void copy_to(torch::nn::Module& model) const;
  const std::map<std::string, torch::Tensor>& tensors() const { return average_; }
  // From a checkpoint's ema.safetensors; every tensor of the model must be there, with its shape.
  void load(const std::string& path);

 private:
  double decay_;
  std::map<std::string, torch::Tensor> average_;  // parameters and buffers by module path
};

}  // namespace sgdrive
