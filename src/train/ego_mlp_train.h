// NAVSIM's Ego Status MLP baseline, trained (docs/reference/navsim.md §1, §10). Torch-free, so the
// CLI can call it without the torch precompiled header; the agent that drives with a run is
// learned_agents/ego_mlp_agent.h.
//
//   sgdrive train ego-mlp --data D --out RUN      →  train_ego_mlp
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "agents/agent.h"

namespace sgdrive {

// The network's input (NAVSIM EgoStatusFeatureBuilder): the current frame's vx, vy, ax, ay and the
// driving command one-hot (left, forward, right, unknown).
std::array<float, 8> ego_status_features(const AgentInput& input);

struct EgoMlpTrainOptions {
  std::string data;         // dataset file
  std::string out;          // RUN/
  std::string config_path;  // {"model": EgoMlpConfig, "train": TrainConfig}; empty: defaults (or the run's, on resume)
  std::string split = "train";
  std::string eval_split = "test";  // L1 on it every train.eval_interval steps, when the data set has it
  bool resume = false;
  int threads = 0;          // scene loading threads, 0 = all cores (torch itself runs on one)
  int64_t stop_after = 0;   // > 0: stop after this many steps (with a checkpoint), as if killed
  bool shard_optimizer = false;  // ZeRO stage 1 over the ranks of a distributed job (TrainRun)
};

struct EgoMlpTrainReport {
  int64_t samples = 0, start_step = 0, steps = 0, total_steps = 0;
  double load_seconds = 0, train_seconds = 0;
  double final_loss = 0;  // L1 of the last step, metres / radians
  double eval_loss = -1;  // L1 on eval_split after training; -1 when not evaluated
  std::string checkpoint;
};

EgoMlpTrainReport train_ego_mlp(const EgoMlpTrainOptions& options);

}  // namespace sgdrive
