// The training loop every stage shares: deterministic data order, AdamW with the schedule of
// TrainConfig, gradient accumulation and clipping, freezing, a JSONL log row per step, periodic
// evaluation and atomic checkpoints that `resume` continues bit for bit.
//
//   TrainSummary s = train_model(config, *model, num_samples,
//       [&](const MicroBatch& batch) { return LossTerms{loss_of(batch.local()), {}}; }, run);
//
// In a distributed job (train/process_group.h) every rank runs it: each computes its rows of every
// micro-batch, the gradients are averaged over the ranks, and rank 0 alone writes the log and the
// checkpoints.
#pragma once

#include <torch/torch.h>

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "train/process_group.h"
#include "train/sharded_adamw.h"
#include "train/train_config.h"

namespace sgdrive {

struct LossTerms {
  torch::Tensor total;                          // scalar, what is minimised
  std::map<std::string, torch::Tensor> terms;   // logged separately (scalars)
};

// One micro-batch as this rank sees it (train/process_group.h): the whole micro-batch's sample
// indices in [0, num_samples), and the rows [rows.begin, rows.end) of it this rank computes (all
// of them in a one-process run). The loss is the mean over this rank's rows; the ranks' gradients
// are averaged, so a W-rank step is the one-process step of the same micro-batch whenever the loss
// is a mean over rows. A loss that draws random numbers draws them for every row and keeps its
// own, so the draws, and the generator's state, are those of a one-process run.
struct MicroBatch {
  std::vector<int64_t> samples;
  RowRange rows;
  std::vector<int64_t> local() const { return {samples.begin() + rows.begin, samples.begin() + rows.end}; }
};
using BatchLoss = std::function<LossTerms(const MicroBatch& batch)>;
// Evaluation figures, logged as {"step": n, "eval": {...}}.
using Evaluation = std::function<std::map<std::string, double>()>;

struct TrainRun {
  std::string dir;          // RUN/: log.jsonl, latest, step-<N>/
  std::string config_json;  // stored with every checkpoint; a resumed run must match it
  bool resume = false;
  std::string label = "train";
  int64_t stop_after = 0;   // > 0: stop (with a checkpoint) once this many steps are done
  // In a distributed job, each rank keeps AdamW's moments for its share of the parameters only
  // (ZeRO stage 1, train/sharded_adamw.h). The same steps either way; not part of the config, so a
  // run may resume with or without it.
  bool shard_optimizer = false;
};

struct TrainSummary {
  int64_t start_step = 0, steps = 0, total_steps = 0;
  double seconds = 0;                       // this process's training time
  double final_loss = 0;                    // total of the last step
  std::map<std::string, double> final_terms;
  std::string checkpoint;                   // folder of the last checkpoint
};

// Gradient L2 norm over `params` (as torch.nn.utils.clip_grad_norm_ computes it); with
// max_norm > 0 gradients are scaled by max_norm / (norm + 1e-6) when that is below 1.
double clip_gradients(const std::vector<torch::Tensor>& params, double max_norm);

// The first prefix of `frozen` that starts no parameter name of `model` ("" when each does).
std::string unmatched_frozen_prefix(const torch::nn::Module& model, const std::vector<std::string>& frozen);

// Sets requires_grad = false on parameters whose name starts with a prefix of `frozen`; returns
// the trainable ones. A prefix matching no parameter is an Error (a typo would train everything).
std::vector<torch::Tensor> apply_freezing(torch::nn::Module& model, const std::vector<std::string>& frozen);

// With config.ema_decay > 0 the run keeps a WeightAverage (checkpointed, resumed), and `model`
// holds the average when train_model returns.
TrainSummary train_model(const TrainConfig& config, torch::nn::Module& model, int64_t num_samples,
                         const BatchLoss& loss, const TrainRun& run, const Evaluation& evaluate = nullptr);

}  // namespace sgdrive
