// Query caches of random scenes for the stage-2 tests.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

#include "train/query_cache.h"

namespace sgdrive::testing {

// A fresh folder per test, removed afterwards.
class CacheDir {
 public:
  explicit CacheDir(const std::string& tag)
      : path_(std::filesystem::temp_directory_path() / ("sgdrive-cache-" + tag + "-" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(path_);
  }
  ~CacheDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string path(const std::string& sub = "") const { return (path_ / sub).string(); }

 private:
  std::filesystem::path path_;
};

// One random scene: 4, 2, 1, 4, 2 tokens of width 16 (no future groups when `dream` is false).
struct RandomScene {
  world_model::QueryStates states;
  torch::Tensor status, history, future;
};
inline RandomScene random_scene(uint64_t seed, bool dream = true) {
  torch::manual_seed(seed);
  const int64_t tokens[] = {4, 2, 1, 4, 2};
  RandomScene s;
  for (int g = 0; g < (dream ? 5 : 3); ++g) s.states.groups[g] = torch::randn({1, tokens[g], 16});
  s.status = torch::randn({8});
  s.history = torch::randn({12});
  s.future = torch::rand({8, 3}) * 1.6 - 0.8;
  return s;
}

inline void add_scene(QueryCacheWriter& writer, int index, bool dream = true) {
  const RandomScene s = random_scene(100 + index, dream);
  writer.add("scene-" + std::to_string(index), s.states, s.status, s.history, s.future);
}

}  // namespace sgdrive::testing
