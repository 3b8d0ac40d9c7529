// SGDrive stage 2 from a finished stage-1 run (docs/reference/sgdrive.md §9.3), torch-free for the
// CLI: the frozen model's query-state cache of each split, then the planner trained on it
// (planner_run.h). The agent that drives with both is learned_agents/sgdrive_agent.h.
//
//   sgdrive train planner --world RUN --data D --out RUN2   →  train_sgdrive_planner
//     RUN2/world.json (the stage-1 run), RUN2/cache-<split>/, then the planner run itself
#pragma once

#include <memory>
#include <string>

#include "train/planner_run.h"

namespace sgdrive {

struct CacheReport {
  int64_t scenes = 0, computed = 0;  // in the cache; computed now (the rest were cached before)
  double seconds = 0;
};

// §9.3: the frozen stage-1 model's query states (under its own mask_mode, §5.3) of every scene of
// `split`, with status, history and normalised GT future, into the cache folder `out`. A folder
// holding part of the split continues where it stopped.
CacheReport cache_query_states(const std::string& world_run, const std::string& data, const std::string& split,
                               const std::string& out, int threads, bool fp16 = false);

struct SGDrivePlannerOptions {
  std::string world_run;          // a finished `sgdrive train world` run
  std::string data;
  std::string out;                // RUN2/
  std::string config_path;        // PlannerRunConfig JSON; empty: the defaults for the world run's preset
  std::string split = "train";
  std::string eval_split = "test";  // cached too, for the validation L1 (skipped when absent)
  bool resume = false;
  bool fp16 = false;              // cache the query states as f16
  int threads = 0;                // 0 = all cores
  int64_t stop_after = 0;
  bool shard_optimizer = false;  // ZeRO stage 1 over the ranks of a distributed job (TrainRun)
};

struct SGDrivePlannerReport {
  CacheReport train_cache, eval_cache;
  PlannerTrainReport planner;
};

SGDrivePlannerReport train_sgdrive_planner(const SGDrivePlannerOptions& options);

}  // namespace sgdrive
