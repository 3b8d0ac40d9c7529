// How a run trains, whatever it trains (ego MLP, SGDrive stages 1–3): length, batch, AdamW, the
// learning-rate schedule, clipping, accumulation, freezing and the log / checkpoint cadence.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/config.h"

namespace sgdrive {

struct TrainConfig {
  // Length: `steps` optimiser updates, or (steps = 0) enough updates for `epochs` passes.
  int64_t steps = 0;
  double epochs = 1;
  int batch_size = 64;       // samples per micro-batch
  int grad_accumulation = 1; // micro-batches per optimiser update
  // AdamW (Loshchilov & Hutter; torch::optim::AdamW). weight_decay = 0 is exactly Adam.
  double lr = 1e-4;
  double min_lr = 0;         // cosine floor
  double weight_decay = 0;
  double beta1 = 0.9, beta2 = 0.999, eps = 1e-8;
  std::string schedule = "cosine";  // "cosine" or "constant" (after the linear warm-up)
  int64_t warmup_steps = 0;
  double grad_clip_norm = 0;        // 0: no clipping (the norm is still logged)
  double ema_decay = 0;             // > 0: keep an exponential moving average of the weights (train/weight_average.h)
  // Parameters whose name starts with one of these are frozen (no gradient, not optimised):
  // e.g. "vision." freezes the vision tower, "mlp1." the projector.
  std::vector<std::string> frozen;
  uint64_t seed = 0;                // model initialisation, data order, torch's generator
  int64_t log_interval = 1;         // JSONL row every n steps
  int64_t eval_interval = 0;        // 0: no evaluation during training
  int64_t checkpoint_interval = 0;  // also every n steps (0: not by steps)
  // Also a checkpoint once this many minutes of training have passed since the last one (0: not
  // by time), so a kill loses minutes, not a stage. The steps are the same either way: a resumed
  // run continues bit for bit.
  double checkpoint_minutes = 5;

  int64_t samples_per_step() const { return int64_t(batch_size) * grad_accumulation; }
  // The number of optimiser updates for a data set of `num_samples`.
  int64_t total_steps(int64_t num_samples) const;
};

void read_config(ConfigReader& reader, TrainConfig& config);

// The fields of a TrainConfig a resumed run may change: they decide when the run logs and saves,
// not what it computes.
inline constexpr const char* kResumableTrainFields[] = {"log_interval", "checkpoint_interval", "checkpoint_minutes"};

// The learning rate of the update with 0-based index `step` of `total_steps`: linear warm-up
// lr·(step+1)/warmup, then constant or cosine from lr to min_lr over the remaining updates.
double learning_rate(const TrainConfig& config, int64_t step, int64_t total_steps);

}  // namespace sgdrive
