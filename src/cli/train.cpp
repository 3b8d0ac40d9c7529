// sgdrive train <model>: one subcommand per trainable model (DESIGN.md train/). The training
// itself is torch code behind the torch-free headers of train/.
#include <fmt/format.h>

#include "cli/commands.h"
#include "common/progress.h"
#include "train/ego_mlp_agent.h"

namespace sgdrive::cli {
namespace {

void run_train_ego_mlp(const EgoMlpTrainOptions& options) {
  const EgoMlpTrainReport r = train_ego_mlp(options);
  if (r.steps == r.start_step) {
    fmt::print("{}: already complete at step {} ({})\n", options.out, r.steps, r.checkpoint);
    return;
  }
  const double per_step = r.train_seconds / double(r.steps - r.start_step);
  fmt::print("trained ego-mlp on {} scenes: steps {}..{} of {} in {} ({:.1f} ms/step, data {}), final L1 loss {:.4f}\n",
             r.samples, r.start_step, r.steps, r.total_steps, format_duration(r.train_seconds), 1e3 * per_step,
             format_duration(r.load_seconds), r.final_loss);
  if (r.eval_loss >= 0) fmt::print("{} L1 loss {:.4f}\n", options.eval_split, r.eval_loss);
  fmt::print("checkpoint {}\n", r.checkpoint);
}

void add_train_ego_mlp(CLI::App& train) {
  auto options = std::make_shared<EgoMlpTrainOptions>();
  CLI::App* cmd = train.add_subcommand("ego-mlp", "NAVSIM's Ego Status MLP baseline: current ego status -> 8 poses");
  cmd->add_option("--data", options->data, "Data set file")->required();
  cmd->add_option("--out", options->out, "Run folder: log.jsonl, checkpoints (step-N/, latest)")->required();
  cmd->add_option("--config", options->config_path,
                  "JSON {\"model\": {...}, \"train\": {...}}; default: NAVSIM's recipe (or the run's own on --resume)");
  cmd->add_option("--split", options->split, "Split to train on")->capture_default_str();
  cmd->add_option("--eval-split", options->eval_split, "Split for the held-out L1 (every train.eval_interval steps)")
      ->capture_default_str();
  cmd->add_flag("--resume", options->resume, "Continue the run in --out from its latest checkpoint");
  cmd->add_option("--threads", options->threads, "Scene loading threads (0 = all cores)")->check(CLI::Range(0, 1024))->capture_default_str();
  cmd->callback([options] { run_train_ego_mlp(*options); });
}

}  // namespace

void add_train(CLI::App& app) {
  CLI::App* train = app.add_subcommand("train", "Train a model (ego-mlp)");
  train->require_subcommand(1);
  add_train_ego_mlp(*train);
}

}  // namespace sgdrive::cli
