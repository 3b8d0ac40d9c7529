// Stage 2 of SGDrive (docs/reference/sgdrive.md §9.3): the DiT planner trained alone on the cached query states
// of the frozen VLM (query_cache.h), validated by the L1 of sampled trajectories. Torch-free, so
// the CLI can call it without the torch precompiled header.
//
//   sgdrive train planner --cache CACHE --out RUN      →  train_planner
#pragma once

#include <cstdint>
#include <string>

#include "model/planner/planner_config.h"
#include "train/train_config.h"

namespace sgdrive {

struct PlannerRunConfig {
  planner::PlannerConfig planner;  // "planner_preset" (small, large, tiny) then "planner" overrides
  // §9.3: AdamW β = (0.9, 0.95), lr 1e-4 → 1e-6 cosine after a linear warm-up, weight decay 1e-4,
  // gradient-norm clip 1.0, batch 16. The paper's 220 epochs (a 200-epoch cosine) over navtrain's
  // 100k scenes; the default here is 200 epochs, and a warm-up of 120 steps ≈ the code's 3 epochs
  // on the tiny train split (612 scenes at batch 16).
  TrainConfig train = [] {
    TrainConfig t;
    t.epochs = 200;
    t.batch_size = 16;
    t.lr = 1e-4;
    t.min_lr = 1e-6;
    t.weight_decay = 1e-4;
    t.beta1 = 0.9;
    t.beta2 = 0.95;
    t.warmup_steps = 120;
    t.grad_clip_norm = 1.0;
    t.log_interval = 10;
    t.eval_interval = 1000;
    return t;
  }();
  int eval_batch = 64;  // scenes per sampling call during validation
};
void read_config(ConfigReader& reader, PlannerRunConfig& config);
// The planner of a stage-2 or stage-3 run config: "planner_preset" (a built-in preset or a file),
// then the "planner" overrides.
void read_planner(ConfigReader& reader, planner::PlannerConfig& config);
// The planner of a run config's text, whatever the stage's other fields (what the agent needs).
planner::PlannerConfig run_planner_config(const std::string& text, const std::string& where);
// `text` is the JSON of a config file ("{}" gives the defaults); `where` names it in errors.
PlannerRunConfig parse_planner_run_config(const std::string& text, const std::string& where);

struct PlannerTrainOptions {
  std::string cache;        // the train split's query cache
  std::string eval_cache;   // validation cache; empty: no validation
  std::string out;          // RUN/
  std::string config_path;  // PlannerRunConfig JSON; empty: defaults (or the run's, on resume)
  bool resume = false;
  int64_t stop_after = 0;   // > 0: stop after this many steps (with a checkpoint), as if killed
  bool shard_optimizer = false;  // ZeRO stage 1 over the ranks of a distributed job (TrainRun)
};

struct PlannerTrainReport {
  int64_t samples = 0, start_step = 0, steps = 0, total_steps = 0;
  double train_seconds = 0;
  double final_loss = 0;  // total loss of the last step
  // Mean |Δ| over poses and (x, y, ψ), metres / radians, of trajectories sampled (with the
  // config's eta, generator seeded with train.seed) for eval_cache after training; -1 when not
  // evaluated.
  double eval_l1 = -1;
  std::string checkpoint;
};

PlannerTrainReport train_planner(const PlannerTrainOptions& options);

}  // namespace sgdrive
