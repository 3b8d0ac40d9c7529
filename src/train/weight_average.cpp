#include "train/weight_average.h"

#include "common/error.h"
#include "train/checkpoint.h"

namespace sgdrive {

WeightAverage::WeightAverage(const torch::nn::Module& model, double decay) : decay_(decay) {
  require(decay > 0 && decay < 1, "ema_decay {} must lie in (0, 1)", decay);
  for (const auto& [name, t] : named_tensors(model)) average_[name] = t.detach().clone();
}

void WeightAverage::update(const torch::nn::Module& model) {
  torch::NoGradGuard no_grad;
  for (const auto& [name, t] : named_tensors(model)) {
    torch::Tensor& avg = average_.at(name);
    if (avg.is_floating_point()) avg.mul_(decay_).add_(t.detach(), 1 - decay_);
    else avg.copy_(t);
  }
}

void WeightAverage::copy_to(torch::nn::Module& model) const {
  torch::NoGradGuard no_grad;
  for (const auto& [name, t] : named_tensors(model)) t.copy_(average_.at(name));
}

void WeightAverage::load(const std::string& path) { read_tensors_into(path, average_); }

}  // namespace sgdrive
