// SGDrive stage 1 (docs/reference/sgdrive.md §9.1–§9.2): 1a driving-QA adaptation (text loss only, the frames'
// QA pairs and the text-only trajectory chat), then 1b world-knowledge SFT (the trajectory chat
// with the query blocks: text loss plus the occupancy, agent and goal heads, §7). Torch-free, for
// the CLI.
//
//   sgdrive train world --config tiny --data D --out RUN   →  train_world
//   RUN/vision/ (the vision pretraining, when on), RUN/stage1a/, RUN/stage1b/: each a train run (log.jsonl, step-N/, latest); RUN/config.json
#pragma once

#include <cstdint>
#include <map>
#include <string>

namespace sgdrive {

struct WorldTrainOptions {
  std::string data;         // dataset file
  std::string vision_data;  // the vision pretraining's data set (its `split`); empty: `data`
  std::string out;          // RUN/
  // A configs/sgdrive preset or a JSON file; empty: "tiny", or on --resume the run's own. Given on
  // --resume, it must be the run's own but for the fields a resume may change (train/checkpoint.h).
  std::string config;
  std::string model;  // a Hugging Face model directory: the config's vlm, tokenizer and init_weights
  std::string split = "train";
  std::string eval_split = "test";  // the world-head evaluation after stage 1b, when the data set has it
  bool resume = false;
  int threads = 0;          // sample building threads (0 = all cores)
  int64_t stop_after = 0;   // > 0: stop after this many steps of the current stage (as if killed)
  bool shard_optimizer = false;  // ZeRO stage 1 over the ranks of a distributed job (TrainRun)
  int64_t max_samples = 0;  // > 0: train on n scenes only, evenly spaced over the split (tests, over-fitting)
};

struct StageReport {
  int64_t examples = 0, start_step = 0, steps = 0, total_steps = 0;
  double seconds = 0;
  std::map<std::string, double> final_terms;  // the last step's loss terms
};

struct WorldTrainReport {
  int64_t samples = 0;
  double load_seconds = 0;
  StageReport vision, stage1a, stage1b;  // vision: the vision pretraining, when the config turns it on
  std::map<std::string, double> evaluation;  // world-head figures on eval_split (empty if not run)
  std::map<std::string, double> vision_evaluation;  // the pretraining head's cells on eval_split (image_objects.h)
  std::string checkpoint;                    // the final stage-1b checkpoint folder
  bool complete = false;                     // both stages finished (false after stop_after)
};

WorldTrainReport train_world(const WorldTrainOptions& options);

// Everything train_world checks before its first step, without training: the run config (a
// preset name or a JSON file) parses, its parts fit, the later stages' sections read, and each
// stage's frozen prefixes name parameters of the network it builds.
void check_world_run_config(const std::string& name_or_path);

}  // namespace sgdrive
