// The order in which a run visits its samples: epoch e is a Fisher–Yates shuffle drawn from
// Rng(derive_seed(seed, e)), and the epochs are concatenated into one endless stream that
// micro-batches cut consecutively (a batch may straddle two epochs). Position k of the stream is a
// pure function of (seed, k), so resuming only needs the number of samples consumed, and the
// order does not depend on thread counts or on where a run was interrupted.
#pragma once

#include <cstdint>
#include <vector>

namespace sgdrive {

class DataOrder {
 public:
  DataOrder(int64_t num_samples, uint64_t seed);

  // Sample indices of stream positions [first, first + count).
  std::vector<int64_t> take(int64_t first, int64_t count);

  int64_t num_samples() const { return num_samples_; }

 private:
  const std::vector<int64_t>& epoch(int64_t e);

  int64_t num_samples_;
  uint64_t seed_;
  int64_t cached_epoch_ = -1;
  std::vector<int64_t> cached_;
};

}  // namespace sgdrive
