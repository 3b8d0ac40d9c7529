// A rank's share of a micro-batch in the stage-1 losses. In a distributed job each rank computes a
// contiguous share of the rows and the ranks' gradients are averaged (train/trainer.h). A loss
// whose normaliser is the whole batch's — a mean over answer tokens, a class-weighted mean, a mean
// over ground-truth agents — divides this rank's sum by the whole batch's normaliser and multiplies
// by the number of ranks: the ranks' mean is then the one-process loss, and so are their averaged
// gradients. In one process (the default) nothing is exchanged.
#pragma once

#include <torch/torch.h>

#include <functional>
#include <vector>

namespace sgdrive::world_model {

struct LossShare {
  int rank = 0, ranks = 1;
  // Each value summed over the ranks (set in a distributed job).
  std::function<std::vector<double>(const std::vector<double>&)> sum_over_ranks;
  // Every rank's values, in rank order (set in a distributed job).
  std::function<std::vector<std::vector<int64_t>>(const std::vector<int64_t>&)> gather;

  // The whole batch's value of a sum of which this rank holds `local`.
  double whole(double local) const;
  // Every rank's `local`, in rank order.
  std::vector<std::vector<int64_t>> every_rank(const std::vector<int64_t>& local) const;
  // This rank's part of the whole batch's mean: `sum` / (the whole batch's count / ranks).
  torch::Tensor divide(const torch::Tensor& sum, double whole_count) const;
};

// F::cross_entropy(logits [N, C], labels [N], weight [C]; undefined = 1)'s mean over the whole
// batch: Σ weight[y] · (−log softmax(logits)[y]) over this rank's rows / the batch's Σ weight[y].
torch::Tensor shared_cross_entropy(const torch::Tensor& logits, const torch::Tensor& labels,
                                   const torch::Tensor& weight, const LossShare& share);

}  // namespace sgdrive::world_model
