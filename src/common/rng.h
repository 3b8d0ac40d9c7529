// Seeded random numbers with results that do not depend on the standard library's distribution
// implementations: xoshiro256** seeded through splitmix64, with our own uniform/normal.
// Independent streams (one per log, per actor, ...) come from derive(), never from shared state,
// which is what makes generation identical whatever the thread count.
#pragma once

#include <cmath>
#include <cstdint>
#include <string_view>
#include <vector>

namespace sgdrive {

// FNV-1a: a stable hash of a name (std::hash is not specified across standard libraries).
uint64_t hash_string(std::string_view text);

// Mixes a seed and a stream index into a new, well-separated seed.
uint64_t derive_seed(uint64_t seed, uint64_t stream);

class Rng {
 public:
  explicit Rng(uint64_t seed = 0);

  uint64_t next_u64();
  double uniform();                                            // [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  int64_t integer(int64_t lo, int64_t hi);                     // inclusive range
  bool bernoulli(double p) { return uniform() < p; }
  double normal(double mean = 0.0, double stddev = 1.0);
  // Index drawn with probability proportional to weights (all >= 0, sum > 0).
  size_t choose(const std::vector<double>& weights);
  Rng derive(uint64_t stream) const { return Rng(derive_seed(seed_, stream)); }
  uint64_t seed() const { return seed_; }

 private:
  uint64_t seed_;
  uint64_t s_[4];
};

}  // namespace sgdrive
