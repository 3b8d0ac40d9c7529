#include "train/trainer.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/atomic_file.h"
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
void prepare_log(const TrainRun& run, int64_t resumed_step) {
  std::string kept;
  if (run.resume && fs::exists(log_path(run))) {
    std::istringstream lines(read_file(log_path(run)));
    for (std::string line; std::getline(lines, line);) {
      const nlohmann::json row = nlohmann::json::parse(line, nullptr, false);
      if (!row.is_discarded() && row.value("step", int64_t(0)) <= resumed_step) kept += line + "\n";
    }
  }
  write_file_atomic(log_path(run), kept);
}

void append_log(const TrainRun& run, const nlohmann::json& row) {
  std::ofstream out(log_path(run), std::ios::app);
  out << row.dump() << "\n";
  require(bool(out.flush()), "{}: cannot write", log_path(run));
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

std::vector<torch::Tensor> apply_freezing(torch::nn::Module& model, const std::vector<std::string>& frozen) {
  std::vector<torch::Tensor> trainable;
  std::vector<bool> used(frozen.size(), false);
  for (auto& p : model.named_parameters()) {
    bool freeze = false;
    for (size_t i = 0; i < frozen.size(); ++i)
      if (p.key().rfind(frozen[i], 0) == 0) freeze = used[i] = true;
    p.value().requires_grad_(!freeze);
    if (!freeze) trainable.push_back(p.value());
  }
  for (size_t i = 0; i < frozen.size(); ++i)
    require(used[i], "train config: 'frozen' prefix '{}' matches no parameter", frozen[i]);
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
  if (run.resume) {
    const std::string stored = checkpoint_config(latest_checkpoint(run.dir));
    require(stored == run.config_json, "{}: the configuration differs from the run's config.json; resume with the same one",
            run.dir);
    state = load_checkpoint(run.dir, model, optimizer);
    spdlog::info("resuming {} at step {}", run.dir, state.step);
    if (average) average->load((fs::path(latest_checkpoint(run.dir)) / kAverageFile).string());
  } else {
    require(!has_checkpoint(run.dir), "{}: already holds a training run; pass --resume or choose another folder", run.dir);
    group.barrier();  // every rank has looked before rank 0 writes
    if (group.main()) fs::create_directories(run.dir);
  }
  group.require_same_weights(model, run.label);
  if (group.main()) prepare_log(run, state.step);
  summary.start_step = state.step;
  rank_rows(group, config.batch_size, run.label + ": batch_size");  // checked before the first step

  DataOrder order(num_samples, config.seed);
  model.train();
  const int64_t end_step = run.stop_after > 0 ? std::min(summary.total_steps, run.stop_after) : summary.total_steps;
  Progress progress(run.label, size_t(std::max<int64_t>(0, end_step - state.step)), "steps");
  const auto start = std::chrono::steady_clock::now();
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
    if (group.size() > 1) {  // the log shows the whole micro-batch's loss: the mean of the ranks'
      std::vector<double> values = {total};
      for (const auto& [name, v] : terms) values.push_back(v);
      values = group.mean(values);
      total = values[0];
      size_t i = 1;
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
    if (state.step == end_step || (config.checkpoint_interval > 0 && state.step % config.checkpoint_interval == 0)) {
      const OptimizerState moments = optimizer.gather_state(group);
      if (group.main())
        summary.checkpoint =
            save_checkpoint(run.dir, model, moments, state, run.config_json, average ? &average->tensors() : nullptr);
      group.barrier();  // no rank reads the run before its checkpoint is whole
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
