// SGDrive stage 3 (docs/reference/sgdrive.md §9.4): the stage-2 planner fine-tuned with DiffGRPO
// (model/planner/diff_grpo.h) on the PDM score of its own rollouts — the stage-2 query cache of
// the train split for the conditioning, the metric caches of the same scenes for the reward, a
// frozen copy of the stage-2 planner as the behaviour-cloning reference. Torch-free, for the CLI.
//
//   sgdrive train rft --planner RUN2 --data D --out RUN3   →  train_rft
//     RUN3/world.json   the stage-1 run, as RUN2's: `--agent sgdrive --checkpoint RUN3` drives
//     RUN3/planner.json the stage-2 run it starts from
//     RUN3/stage3.json  its config when none is given: the stage-1 run config's "stage3" section
#pragma once

#include <cstdint>
#include <string>

namespace sgdrive {

struct RftOptions {
  std::string planner_run;  // a finished `sgdrive train planner` run (its cache-<split> is reused)
  std::string data;         // the data set the planner run cached (scenes for the metric caches)
  std::string out;          // RUN3/
  std::string config_path;  // {"train": …, "rft": …}; empty: the stage-1 run config's "stage3"
  std::string split = "train";
  // The held-out split whose PDMS is logged once an epoch ({"step", "eval": {"pdms"}}), read from
  // the planner run's cache-<eval_split> and scored with its metric caches; none when the planner
  // run has no such cache, or when empty.
  std::string eval_split = "test";
  bool resume = false;
  int threads = 0;          // metric caches and scoring; 0 = all cores
  int64_t stop_after = 0;   // > 0: stop after this many steps (with a checkpoint), as if killed
  bool shard_optimizer = false;  // ZeRO stage 1 over the ranks of a distributed job (TrainRun)
};

// Reads a stage-3 config as `train rft` will (an Error naming `where` and the field): a stage-1
// run config's "stage3" section is checked before stage 1 starts.
void check_rft_config(const std::string& text, const std::string& where);

struct RftReport {
  int64_t scenes = 0, start_step = 0, steps = 0, total_steps = 0;
  double cache_seconds = 0, train_seconds = 0;
  // Mean PDMS (the evaluation weights) of the rollouts of the first and the last step of this
  // process: what the policy gradient climbs.
  double first_reward = 0, final_reward = 0;
  std::string checkpoint;
};

RftReport train_rft(const RftOptions& options);

}  // namespace sgdrive
