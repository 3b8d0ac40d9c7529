#include "model/world_model/loss_share.h"

namespace sgdrive::world_model {

double LossShare::whole(double local) const { return sum_over_ranks ? sum_over_ranks({local})[0] : local; }

std::vector<std::vector<int64_t>> LossShare::every_rank(const std::vector<int64_t>& local) const {
  return gather ? gather(local) : std::vector<std::vector<int64_t>>{local};
}

torch::Tensor LossShare::divide(const torch::Tensor& sum, double whole_count) const {
  return sum / (whole_count / ranks);
}

torch::Tensor shared_cross_entropy(const torch::Tensor& logits, const torch::Tensor& labels,
                                   const torch::Tensor& weight, const LossShare& share) {
  const torch::Tensor nll = -torch::log_softmax(logits, 1).gather(1, labels.view({-1, 1})).squeeze(1);
  const torch::Tensor w = weight.defined() ? weight.index_select(0, labels) : torch::ones_like(nll);
  return share.divide((w * nll).sum(), share.whole(w.sum().item<double>()));
}

}  // namespace sgdrive::world_model
