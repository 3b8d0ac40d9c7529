#include "train/data_order.h"

#include <numeric>

#include "common/error.h"
#include "common/rng.h"

namespace sgdrive {

DataOrder::DataOrder(int64_t num_samples, uint64_t seed) : num_samples_(num_samples), seed_(seed) {
  require(num_samples > 0, "training: the data set has no samples");
}

const std::vector<int64_t>& DataOrder::epoch(int64_t e) {
  if (e != cached_epoch_) {
    cached_.resize(num_samples_);
    std::iota(cached_.begin(), cached_.end(), 0);
    Rng rng(derive_seed(seed_, uint64_t(e)));
    for (int64_t i = num_samples_ - 1; i > 0; --i) std::swap(cached_[i], cached_[rng.integer(0, i)]);
    cached_epoch_ = e;
  }
  return cached_;
}

std::vector<int64_t> DataOrder::take(int64_t first, int64_t count) {
  std::vector<int64_t> out;
  out.reserve(count);
  for (int64_t k = first; k < first + count; ++k) out.push_back(epoch(k / num_samples_)[k % num_samples_]);
  return out;
}

}  // namespace sgdrive
