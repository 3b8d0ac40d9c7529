// The training loop every stage shares: deterministic data order, AdamW with the schedule of
// TrainConfig, gradient accumulation and clipping, freezing, a JSONL log row per step, periodic
// evaluation and atomic checkpoints that `resume` continues bit for bit.
//
//   TrainSummary s = train_model(config, *model, num_samples,
//       [&](const std::vector<int64_t>& batch) { return LossTerms{loss_of(batch), {}}; }, run);
#pragma once

#include <torch/torch.h>

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "train/train_config.h"

namespace sgdrive {

struct LossTerms {
  torch::Tensor total;                          // scalar, what is minimised
  std::map<std::string, torch::Tensor> terms;   // logged separately (scalars)
};

// The loss of one micro-batch: sample indices in [0, num_samples).
using BatchLoss = std::function<LossTerms(const std::vector<int64_t>& samples)>;
// Evaluation figures, logged as {"step": n, "eval": {...}}.
using Evaluation = std::function<std::map<std::string, double>()>;

struct TrainRun {
  std::string dir;          // RUN/: log.jsonl, latest, step-<N>/
  std::string config_json;  // stored with every checkpoint; a resumed run must match it
  bool resume = false;
  std::string label = "train";
  int64_t stop_after = 0;   // > 0: stop (with a checkpoint) once this many steps are done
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

// Sets requires_grad = false on parameters whose name starts with a prefix of `frozen`; returns
// the trainable ones. A prefix matching no parameter is an Error (a typo would train everything).
std::vector<torch::Tensor> apply_freezing(torch::nn::Module& model, const std::vector<std::string>& frozen);

torch::optim::AdamW make_optimizer(const TrainConfig& config, const std::vector<torch::Tensor>& params);

// With config.ema_decay > 0 the run keeps a WeightAverage (checkpointed, resumed), and `model`
// holds the average when train_model returns.
TrainSummary train_model(const TrainConfig& config, torch::nn::Module& model, int64_t num_samples,
                         const BatchLoss& loss, const TrainRun& run, const Evaluation& evaluate = nullptr);

}  // namespace sgdrive
