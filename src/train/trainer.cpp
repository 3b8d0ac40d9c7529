#include "train/trainer.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/atomic_file.h"
#include "common/config.h"
#include "common/error.h"
#include "common/progress.h"
#include "train/checkpoint.h"
#include "train/data_order.h"
#include "train/weight_average.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;

std::string log_path(const TrainRun& run) { return (fs::path(run.dir) / "log.jsonl").string(); }

// A fresh run starts an empty log; a resumed one keeps the rows up to its checkpoint's step, so
// the log reads as if the run had never stopped.
void prepare_log(const TrainRun& run, bool resume, int64_t resumed_step) {
  std::string kept;
  if (resume && fs::exists(log_path(run))) {
    std::istringstream lines(read_file(log_path(run)));
    for (std::string line; std::getline(lines, line);) {
      const nlohmann::json row = parse_json_or_null(line);  // a killed writer's last line may be cut
      const auto step = row.find("step");  // end() for a cut line (null) or a row without one
      if (step != row.end() && step->is_number_integer() && step->get<int64_t>() <= resumed_step)
        kept += line + "\n";
    }
  }
  write_file_atomic(log_path(run), kept);
}

void append_log(const TrainRun& run, const nlohmann::json& row) { append_line(log_path(run), row.dump() + "\n"); }

// A checkpoint's state must be one this run could have reached: a damaged or foreign state.json
// would otherwise read as a finished run, or resume mid-epoch at the wrong sample.
void require_reachable(const TrainState& state, const TrainConfig& config, int64_t total_steps, const std::string& dir) {
  require(state.step <= total_steps, "{}/state.json: field 'step' = {} is beyond the run's {} steps", dir, state.step,
          total_steps);
  require(state.samples_seen == state.step * config.samples_per_step(),
          "{}/state.json: field 'samples_seen' = {} is not step {} × {} samples per step", dir, state.samples_seen,
          state.step, config.samples_per_step());
}

double minutes_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::ratio<60>>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

double clip_gradients(const std::vector<torch::Tensor>& params, double max_norm) {
  std::vector<torch::Tensor> norms;
  for (const torch::Tensor& p : params)
    if (p.grad().defined()) norms.push_back(p.grad().norm());
  if (norms.empty()) return 0;
  const double norm = torch::stack(norms).norm().item<double>();
  const double coef = max_norm / (norm + 1e-6);
  if (max_norm > 0 && coef < 1)
    for (const torch::Tensor& p : params)
      if (p.grad().defined()) p.grad().mul_(coef);
  return norm;
}

std::string unmatched_frozen_prefix(const torch::nn::Module& model, const std::vector<std::string>& frozen) {
  const auto params = model.named_parameters();
  for (const std::string& prefix : frozen)
    if (std::none_of(params.begin(), params.end(), [&](const auto& p) { return p.key().rfind(prefix, 0) == 0; }))
      return prefix;
  return "";
}

std::vector<torch::Tensor> apply_freezing(torch::nn::Module& model, const std::vector<std::string>& frozen) {
  const std::string unmatched = unmatched_frozen_prefix(model, frozen);
  require(unmatched.empty(), "train config: 'frozen' prefix '{}' matches no parameter", unmatched);
  std::vector<torch::Tensor> trainable;
  for (auto& p : model.named_parameters()) {
    const bool freeze = std::any_of(frozen.begin(), frozen.end(),
                                    [&](const std::string& prefix) { return p.key().rfind(prefix, 0) == 0; });
    p.value().requires_grad_(!freeze);
    if (!freeze) trainable.push_back(p.value());
  }
  require(!trainable.empty(), "train config: every parameter is frozen");
  return trainable;
}

TrainSummary train_model(const TrainConfig& config, torch::nn::Module& model, int64_t num_samples,
                         const BatchLoss& loss, const TrainRun& run, const Evaluation& evaluate) {
  // A stage starts without gradients, as a resumed one does: one left by an earlier stage in this
  // process would make AdamW decay (and keep moments for) a parameter this stage never trains,
  // e.g. stage 1a's read-out head after the vision pretraining, and a resume would then not be exact.
  for (torch::Tensor& p : model.parameters()) p.mutable_grad() = torch::Tensor();
  ProcessGroup& group = ProcessGroup::world();
  const std::vector<torch::Tensor> params = apply_freezing(model, config.frozen);
  const ParameterShare share = run.shard_optimizer ? ParameterShare{group.rank(), group.size()} : ParameterShare{};
  ShardedAdamW optimizer(config, model, params, share);
  TrainSummary summary;
  summary.total_steps = config.total_steps(num_samples);
  TrainState state;
  std::optional<WeightAverage> average;
  if (config.ema_decay > 0) average.emplace(model, config.ema_decay);
  // A run killed before its first checkpoint has nothing to resume: it starts again.
  const bool resume = run.resume && has_checkpoint(run.dir);
  std::optional<RunLock> lock;  // rank 0 writes the run, and nothing else may meanwhile
  if (resume) {
    if (group.main()) lock.emplace(run.dir);
    const std::string latest = latest_checkpoint(run.dir);
    require_resumable_config(checkpoint_config(latest), run.config_json, run.dir);
    state = load_checkpoint(run.dir, model, optimizer);
    require_reachable(state, config, summary.total_steps, latest);
    spdlog::info("resuming {} at step {}", run.dir, state.step);
    if (average) average->load((fs::path(latest) / kAverageFile).string());
  } else {
    require(run.resume || !has_checkpoint(run.dir), "{}: already holds a training run; pass --resume or choose another folder",
            run.dir);
    if (run.resume) spdlog::info("{}: no checkpoint yet; starting the run", run.dir);
    group.barrier();  // every rank has looked before rank 0 writes
    if (group.main()) {  // the run's config from its start: what a --resume before the first checkpoint reads
      fs::create_directories(run.dir);
      lock.emplace(run.dir);
      write_file_atomic((fs::path(run.dir) / "config.json").string(), run.config_json);
    }
  }
  group.require_same_weights(model, run.label);
  if (group.main()) prepare_log(run, resume, state.step);
  summary.start_step = state.step;
  rank_rows(group, config.batch_size, run.label + ": batch_size");  // checked before the first step

  DataOrder order(num_samples, config.seed);
  model.train();
  const int64_t end_step = run.stop_after > 0 ? std::min(summary.total_steps, run.stop_after) : summary.total_steps;
  Progress progress(run.label, size_t(std::max<int64_t>(0, end_step - state.step)), "steps");
  const auto start = std::chrono::steady_clock::now();
  auto last_checkpoint = start;
  while (state.step < end_step) {
    const auto step_start = std::chrono::steady_clock::now();
    const double lr = learning_rate(config, state.step, summary.total_steps);
    optimizer.set_lr(lr);
    optimizer.zero_grad();
    double total = 0;
    std::map<std::string, double> terms;
    for (int micro = 0; micro < config.grad_accumulation; ++micro) {
      MicroBatch batch{order.take(state.samples_seen, config.batch_size), {}};
      batch.rows = rank_rows(group, config.batch_size, run.label);
      const LossTerms l = loss(batch);
      state.samples_seen += config.batch_size;
      (l.total / config.grad_accumulation).backward();
      const double value = l.total.item<double>();
      require(std::isfinite(value), "{}: the loss is not finite at step {}{}", run.label, state.step + 1,
              group.size() > 1 ? fmt::format(" on rank {}", group.rank()) : "");
      total += value / config.grad_accumulation;
      for (const auto& [name, t] : l.terms) terms[name] += t.item<double>() / config.grad_accumulation;
    }
    const ProcessGroup::Traffic traffic = group.average_gradients(params);
    double minutes_unsaved = minutes_since(last_checkpoint);
    if (group.size() > 1) {  // the log shows the whole micro-batch's loss: the mean of the ranks'
      std::vector<double> values = {total, minutes_unsaved};
      for (const auto& [name, v] : terms) values.push_back(v);
      values = group.mean(values);  // the ranks agree on the time too: saving is collective
      total = values[0];
      minutes_unsaved = values[1];
      size_t i = 2;
      for (auto& [name, v] : terms) v = values[i++];
    }
    const double grad_norm = clip_gradients(params, config.grad_clip_norm);
    optimizer.step();
    const ProcessGroup::Traffic shares = optimizer.share_updates(group);
    if (average) average->update(model);
    ++state.step;
    summary.final_loss = total;
    summary.final_terms = terms;

    if (group.main() && (state.step % config.log_interval == 0 || state.step == end_step)) {
      nlohmann::json row = {{"step", state.step}, {"lr", lr}, {"loss", total}};
      for (const auto& [name, v] : terms) row[name] = v;
      row["grad_norm"] = grad_norm;
      if (group.size() > 1) {  // what the gradients' all-reduce cost this step
        row["allreduce_seconds"] = traffic.seconds;
        row["allreduce_bytes"] = traffic.bytes;
      }
      if (run.shard_optimizer && group.size() > 1) {  // and the broadcast of the updated shares
        row["broadcast_seconds"] = shares.seconds;
        row["broadcast_bytes"] = shares.bytes;
      }
      row["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - step_start).count();
      append_log(run, row);
    }
    if (group.main() && evaluate && config.eval_interval > 0 && state.step % config.eval_interval == 0) {
      model.eval();
      append_log(run, {{"step", state.step}, {"eval", evaluate()}});
      model.train();
    }
    const bool by_steps = config.checkpoint_interval > 0 && state.step % config.checkpoint_interval == 0;
    const bool by_time = config.checkpoint_minutes > 0 && minutes_unsaved >= config.checkpoint_minutes;
    if (state.step == end_step || by_steps || by_time) {
      const OptimizerState moments = optimizer.gather_state(group);
      if (group.main())
        summary.checkpoint =
            save_checkpoint(run.dir, model, moments, state, run.config_json, average ? &average->tensors() : nullptr);
      group.barrier();  // no rank reads the run before its checkpoint is whole
      last_checkpoint = std::chrono::steady_clock::now();
    }
    progress.advance();
  }
  progress.finish();
  group.require_same_weights(model, run.label + ", after training");  // the ranks took the same steps
  summary.steps = state.step;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (summary.checkpoint.empty())
    summary.checkpoint = latest_checkpoint(run.dir);  // resumed a finished run, or not rank 0
  if (average) average->copy_to(model);  // the caller evaluates what inference will run
  return summary;
}

}  // namespace sgdrive
