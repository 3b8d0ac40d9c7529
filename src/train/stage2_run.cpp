#include "train/stage2_train.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>
#include <set>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/parallel.h"
#include "common/progress.h"
#include "model/planner/sgdrive_planner.h"
#include "model/torch_threads.h"
#include "train/checkpoint.h"
#include "train/process_group.h"
#include "train/query_cache.h"
#include "train/sgdrive_inference.h"
#include "train/stage_runs.h"
#include "train/stage1_run.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;

// The query states of `tokens`, in order, into `writer`: chunks of 32 scenes, so that memory holds
// one chunk's images and LiDAR grids, on parallel threads.
void compute_query_states(WorldRun& world, const Dataset& dataset, const std::vector<std::string>& tokens,
                          QueryCacheWriter& writer, int threads, const std::string& label) {
  const size_t chunk = 32;
  Progress progress(label, tokens.size(), "scenes");
  for (size_t begin = 0; begin < tokens.size(); begin += chunk) {
    const size_t end = std::min(tokens.size(), begin + chunk);
    std::vector<WorldSample> samples(end - begin);
    std::vector<planner::PlannerInputs> inputs(samples.size());
    parallel_for(samples.size(), resolve_threads(threads), [&](size_t i) {
      torch::NoGradGuard no_grad;  // per thread: grad mode is thread-local
      const std::string& token = tokens[begin + i];
      samples[i] = build_world_sample(load_world_sample_scene(dataset, token, world.config.features), world.config.features);
      inputs[i] = planner_inputs(world, samples[i]);
      progress.advance();
    });
    for (size_t i = 0; i < samples.size(); ++i) {
      const WorldSample& s = samples[i];
      writer.add(s.token, inputs[i].states, inputs[i].status[0], inputs[i].history[0],
                 torch::tensor(s.future_normalized).reshape({-1, 3}));
    }
  }
  writer.finish();
  progress.finish();
}

// In a distributed job: each rank computes a contiguous share of the scenes not cached yet into a
// cache of its own (out/rank-R, resumable like any cache); rank 0 then copies them into `out` in
// the split's order, which makes the very shards one process writes, and removes the rank caches.
void cache_on_every_rank(ProcessGroup& group, WorldRun& world, const Dataset& dataset,
                         const std::vector<std::string>& todo, const std::string& out, int threads,
                         const QueryCacheOptions& options, const std::string& label) {
  auto share = [&](int rank) {
    const RowRange r = contiguous_share(int64_t(todo.size()), rank, group.size());
    return std::pair<size_t, size_t>{size_t(r.begin), size_t(r.end)};
  };
  auto rank_dir = [&](int rank) { return (fs::path(out) / fmt::format("rank-{}", rank)).string(); };
  const auto [begin, end] = share(group.rank());
  spdlog::info("rank {} of {} caches scenes {}..{} of the {} to cache", group.rank(), group.size(), begin + 1, end,
               todo.size());
  if (end > begin) {
    QueryCacheWriter mine(rank_dir(group.rank()), options);
    std::vector<std::string> mine_todo;
    for (size_t i = begin; i < end; ++i)
      if (!mine.contains(todo[i])) mine_todo.push_back(todo[i]);
    compute_query_states(world, dataset, mine_todo, mine, threads,
                         fmt::format("{} (rank {} of {})", label, group.rank(), group.size()));
  }
  group.barrier(std::chrono::hours(24));  // a large split takes long; a failed rank still ends the wait
  if (group.main()) {
    QueryCacheWriter writer(out, options);
    for (int rank = 0; rank < group.size(); ++rank) {
      const auto [first, last] = share(rank);
      if (last == first) continue;
      const QueryCache part(rank_dir(rank));
      std::map<std::string, int64_t> row;
      for (size_t i = 0; i < part.tokens().size(); ++i) row[part.tokens()[i]] = int64_t(i);
      for (size_t i = first; i < last; ++i) {
        const auto found = row.find(todo[i]);
        require(found != row.end(), "{}: scene {} is missing", rank_dir(rank), todo[i]);
        const CachedBatch b = part.batch({found->second});
        writer.add(todo[i], b.inputs.states, b.inputs.status[0], b.inputs.history[0], b.future[0]);
      }
    }
    writer.finish();
    for (int rank = 0; rank < group.size(); ++rank) fs::remove_all(rank_dir(rank));
  }
  group.barrier(std::chrono::hours(1));  // no rank reads `out` before it is whole
}

}  // namespace

CacheReport cache_query_states(const std::string& world_run, const std::string& data, const std::string& split,
                               const std::string& out, int threads, bool fp16) {
  const auto start = std::chrono::steady_clock::now();
  // Scenes run on parallel threads, as the evaluator plans them (twice the throughput of batches),
  // and one at a time, as the agent sees them: no padding, the very states of inference.
  use_one_intra_op_thread();
  ProcessGroup& group = ProcessGroup::world();
  WorldRun world = load_world_run(world_run);
  const Dataset dataset(data);
  const QueryCacheOptions options{fp16, 256};
  CacheReport report;
  std::vector<std::string> todo;  // the scenes not cached yet
  if (group.size() == 1) {
    QueryCacheWriter writer(out, options);
    for (const std::string& token : dataset.scene_tokens(split))
      if (!writer.contains(token)) todo.push_back(token);
    compute_query_states(world, dataset, todo, writer, threads, "cache " + split);
    report.scenes = writer.size();
  } else {
    // Only rank 0 writes `out`, and only after every rank has read which scenes it holds.
    std::set<std::string> cached;
    if (fs::exists(fs::path(out) / "index.json")) {
      const QueryCache existing(out);
      cached.insert(existing.tokens().begin(), existing.tokens().end());
    }
    for (const std::string& token : dataset.scene_tokens(split))
      if (!cached.count(token)) todo.push_back(token);
    cache_on_every_rank(group, world, dataset, todo, out, threads, options, "cache " + split);
    report.scenes = int64_t(cached.size() + todo.size());
  }
  report.computed = int64_t(todo.size());
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

SGDrivePlannerReport train_sgdrive_planner(const SGDrivePlannerOptions& options) {
  // In a distributed job rank 0 links the world run first; every rank then computes its share of the caches.
  ProcessGroup& group = ProcessGroup::world();
  SGDrivePlannerReport report;
  const std::string train_cache = (fs::path(options.out) / ("cache-" + options.split)).string();
  std::string eval_cache;
  const std::vector<std::string> splits = Dataset(options.data).splits();
  if (!options.eval_split.empty() && std::find(splits.begin(), splits.end(), options.eval_split) != splits.end())
    eval_cache = (fs::path(options.out) / ("cache-" + options.eval_split)).string();
  std::string config_path;
  group.main_first([&] {
    link_world_run(options.out, options.world_run);
    config_path = stage_config_path(options.config_path, options.out, options.world_run, "stage2", /*optional=*/false);
  });
  // Every rank computes a share of the scenes (cache_query_states).
  report.train_cache =
      cache_query_states(options.world_run, options.data, options.split, train_cache, options.threads, options.fp16);
  if (!eval_cache.empty())
    report.eval_cache = cache_query_states(options.world_run, options.data, options.eval_split, eval_cache,
                                           options.threads, options.fp16);
  PlannerTrainOptions train;
  train.cache = train_cache;
  train.eval_cache = eval_cache;
  train.out = options.out;
  train.config_path = config_path;
  train.resume = options.resume && has_checkpoint(options.out);  // a run killed while caching starts fresh
  train.stop_after = options.stop_after;
  train.shard_optimizer = options.shard_optimizer;
  report.planner = train_planner(train);
  return report;
}

}  // namespace sgdrive
