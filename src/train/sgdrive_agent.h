// SGDrive end to end (docs/reference/sgdrive.md §9.3, §10), torch-free for the CLI: the stage-2 hidden-state
// cache of a finished stage-1 run, stage 2 on it, and the agent that drives with both.
//
//   sgdrive train planner --world RUN --data D --out RUN2   →  train_sgdrive_planner
//     RUN2/world.json (the stage-1 run), RUN2/cache-<split>/, then the planner run itself
//   sgdrive evaluate --agent sgdrive --checkpoint RUN2      →  load_sgdrive_agent(RUN2)
//   sgdrive evaluate --agent sgdrive_text --checkpoint RUN  →  load_sgdrive_text_agent(RUN)
#pragma once

#include <memory>
#include <string>

#include "agents/agent.h"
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

// What seeds the planner's initial noise: the scene token (every scene its own draw), or the log
// name (consecutive frames of a log share it, so that EPDMS's two-frame extended comfort does
// not see sampling noise alone as a change of plan).
enum class NoiseSeed { per_scene, per_log };
NoiseSeed parse_noise_seed(const std::string& name);  // "per-scene" | "per-log"

// The agent of a stage-2 run (its world.json names the stage-1 run): per scene the §10 path —
// tiles → ViT → projector → prompt with queries → one prefill → query states → DDIM — with the
// sampling noise seeded as `noise` says, so a scene always gets the same trajectory.
std::unique_ptr<Agent> load_sgdrive_agent(const std::string& planner_run, NoiseSeed noise = NoiseSeed::per_scene);

// How the text agent decodes its answer: `free`, greedy over every token (the paper's setting);
// `constrained`, greedy over the tokens that keep the text in trajectory_answer()'s format
// (features/prompt.h is_trajectory_answer_prefix) — the same answer wherever free decoding writes
// that format, and a parseable one where it would not. Its counters say how often that was.
enum class TextDecoding { free, constrained };
TextDecoding parse_text_decoding(const std::string& name);  // "free" | "constrained"

// The stage-1 model's own text trajectory (the paper's Table 3 setting): per scene the prompt of
// §2.5 with its queries, one prefill, greedy decoding of the answer, and its "[PT, (x, y, ψ), …]"
// parsed. An answer without 8 parseable poses is an Error (the evaluator's row turns invalid).
std::unique_ptr<Agent> load_sgdrive_text_agent(const std::string& world_run,
                                               TextDecoding decoding = TextDecoding::free);

}  // namespace sgdrive
