// Corrupted copies of a good file for the parsers' robustness tests: every truncation, then
// single-byte corruptions at pseudo-random places (a fixed linear congruential sequence).
#pragma once

#include <cstdint>
#include <functional>
#include <string>

namespace sgdrive {

inline int for_each_corruption(const std::string& good, uint64_t seed, int corruptions,
                               const std::function<void(const std::string&)>& attempt) {
  for (size_t n = 0; n < good.size(); ++n) attempt(good.substr(0, n));
  uint64_t state = seed;
  for (int i = 0; i < corruptions; ++i) {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    std::string bytes = good;
    bytes[(state >> 33) % bytes.size()] = char(state >> 13);
    attempt(bytes);
  }
  return int(good.size()) + corruptions;
}

}  // namespace sgdrive
