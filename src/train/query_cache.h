// The stage-2 hidden-state cache (docs/reference/sgdrive.md §8.1, §9.3): the frozen VLM's query states of every
// scene, written once, then read by the planner's training for many epochs.
//
// A cache folder holds
//   index.json                 layout (dtype, width, tokens per group, status / history / poses)
//                              and the shards in order, each with its scene tokens
//   shard-00000.safetensors …  per shard of n scenes: occ, agent, goal, occ_future, agent_future
//                              [n, tokens, d] (f32 or f16; a group with 0 tokens is absent),
//                              status [n, 8], history [n, 12], future [n, 8, 3] (f32, §2.6
//                              normalised)
// Shards and the index are written atomically, the index after its shard, so the index only ever
// names complete shards; a killed caching run loses at most the scenes of its unwritten shard,
// and a new writer on the folder continues after the cached scenes.
#pragma once

#include <torch/torch.h>

#include <array>
#include <functional>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "model/planner/sgdrive_planner.h"
#include "model/vlm/safetensors.h"

namespace sgdrive {

struct QueryCacheLayout {
  bool fp16 = false;  // query states on disk in f16 (half the size) instead of f32
  int64_t width = 0;  // d
  std::array<int64_t, world_model::kQueryGroups> tokens{};  // per group, 0 = absent
  int64_t status_dim = 8, history_dim = 12, poses = 8;
  bool operator==(const QueryCacheLayout& other) const;
};

struct QueryCacheOptions {
  bool fp16 = false;
  int shard_size = 256;  // scenes per shard
};

class QueryCacheWriter {
 public:
  // Creates `dir`, or continues the cache in it (whose dtype must match options.fp16).
  QueryCacheWriter(std::string dir, QueryCacheOptions options);

  bool contains(const std::string& token) const { return cached_.count(token) > 0; }
  int64_t size() const { return int64_t(cached_.size()); }  // scenes written or buffered

  // One scene: `states` per group [1, tokens, d] (undefined = a group of 0 tokens), status
  // [status_dim], history [history_dim], future_normalized [poses, 3] (a leading batch dimension
  // of 1 is accepted). The first scene of a new cache fixes the layout; later ones must match it,
  // be finite and have a token not cached yet.
  void add(const std::string& token, const world_model::QueryStates& states, const torch::Tensor& status,
           const torch::Tensor& history, const torch::Tensor& future_normalized);
  // Writes the buffered scenes as a last (shorter) shard. A full shard is written by add().
  void finish();

 private:
  void write_shard();

  std::string dir_;
  QueryCacheOptions options_;
  bool has_layout_ = false;
  QueryCacheLayout layout_;
  std::vector<std::vector<std::string>> shard_tokens_;  // of the written shards
  std::set<std::string> cached_;
  std::vector<std::string> pending_tokens_;
  std::vector<std::vector<torch::Tensor>> pending_;  // per field (5 groups, status, history, future)
};

// A batch read from the cache: float32 tensors, ready for the planner.
struct CachedBatch {
  planner::PlannerInputs inputs;
  torch::Tensor future;  // [B, poses, 3], normalised
};

class QueryCache {
 public:
  // Validates the index and every shard (files present, tensor shapes and dtypes, row counts);
  // any problem is an Error naming the file and the field.
  explicit QueryCache(const std::string& dir);

  const std::string& dir() const { return dir_; }
  const QueryCacheLayout& layout() const { return layout_; }
  int64_t size() const { return int64_t(tokens_.size()); }
  const std::vector<std::string>& tokens() const { return tokens_; }  // in cache order
  CachedBatch batch(const std::vector<int64_t>& samples) const;     // indices in [0, size())

 private:
  std::string dir_;
  QueryCacheLayout layout_;
  std::vector<std::string> tokens_;
  std::vector<std::unique_ptr<vlm::SafetensorsFile>> shards_;
  std::vector<std::pair<int, int64_t>> location_;  // sample → (shard, row)
};

// Every scene of `cache` planned by `model`, in the cache's order and in batches of at most
// `batch_size`, all from one generator seeded with `seed` (its own: torch's default one stays as it
// was): `use(first, batch, plans)` with the batch's first index and the plans [B, poses, 3]
// (normalised). The held-out figures of stages 2 and 3.
void sample_cache(planner::SGDrivePlanner& model, const QueryCache& cache, int64_t batch_size, uint64_t seed,
                  const std::function<void(int64_t first, const CachedBatch& batch, const torch::Tensor& plans)>& use);

}  // namespace sgdrive
