// sgdrive train <model>: one subcommand per trainable model (DESIGN.md train/). The training
// itself is torch code behind the torch-free headers of train/.
#include <fmt/format.h>

#include "cli/commands.h"
#include "common/progress.h"
#include "train/ego_mlp_train.h"
#include "train/job.h"
#include "train/rft_run.h"
#include "train/stage2_train.h"
#include "train/stage1_train.h"

namespace sgdrive::cli {
namespace {

void add_shard_optimizer(CLI::App* cmd, bool& shard) {
  cmd->add_flag("--shard-optimizer", shard,
                "In a distributed job, keep AdamW's moments for 1/N of the parameters on each of the N ranks (ZeRO "
                "stage 1): the same steps, less memory per rank; a run may resume with or without it");
}

void run_train_ego_mlp(const EgoMlpTrainOptions& options) {
  const EgoMlpTrainReport r = train_ego_mlp(options);
  if (!job_place().main()) return;  // in a distributed job rank 0 reports for all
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
  add_shard_optimizer(cmd, options->shard_optimizer);
  cmd->callback([options] { run_train_ego_mlp(*options); });
}

void print_stage(const char* name, const StageReport& r) {
  if (r.total_steps == 0) return;
  std::string terms;
  for (const auto& [key, value] : r.final_terms) terms += fmt::format(" {} {:.4f}", key, value);
  const double per_step = r.steps > r.start_step ? r.seconds / double(r.steps - r.start_step) : 0;
  fmt::print("{}: {} examples, steps {}..{} of {} in {} ({:.2f} s/step); last step:{}\n", name, r.examples,
             r.start_step, r.steps, r.total_steps, format_duration(r.seconds), per_step, terms);
}

void run_train_world(const WorldTrainOptions& options) {
  const WorldTrainReport r = train_world(options);
  if (!job_place().main()) return;  // in a distributed job rank 0 reports for all
  fmt::print("stage 1 on {} scenes (samples built in {})\n", r.samples, format_duration(r.load_seconds));
  print_stage("vision pretraining", r.vision);
  for (const auto& [key, value] : r.vision_evaluation) fmt::print("  vision {:<21} {:.4f}\n", key, value);
  print_stage("stage 1a", r.stage1a);
  print_stage("stage 1b", r.stage1b);
  for (const auto& [key, value] : r.evaluation) fmt::print("  {:<28} {:.4f}\n", key, value);
  if (r.complete) fmt::print("checkpoint {}\n", r.checkpoint);
  else fmt::print("stopped early; continue with --resume\n");
}

void add_train_world(CLI::App& train) {
  auto options = std::make_shared<WorldTrainOptions>();
  CLI::App* cmd = train.add_subcommand(
      "world", "SGDrive stage 1: 1a driving-QA adaptation (text loss), then 1b world-knowledge SFT (text + occupancy, "
               "agent and goal heads over the world queries)");
  cmd->add_option("--data", options->data, "Data set file")->required();
  cmd->add_option("--out", options->out,
                  "Run folder: config.json, vision/ and vision_world.sqlite (when on), stage1a/, stage1b/ (log.jsonl, "
                  "checkpoints), detection_thresholds.json, eval-<split>.json")
      ->required();
  cmd->add_option("--config", options->config,
                  "Run config: a preset (tiny, tiny-bench, sgdrive-2b) or a JSON file {vlm, world_model, tokenizer, tiling, "
                  "features, qa, vision_pretraining, run_stage1a, stage1a, stage1b}; default: tiny, or on --resume the "
                  "run's own (given on --resume, it may differ from the run's in log_interval, checkpoint_interval and "
                  "checkpoint_minutes only)");
  cmd->add_option("--model", options->model,
                  "A Hugging Face InternVL3 model directory (config.json, tokenizer.json, model.safetensors or shards): "
                  "stage 1 starts from its weights, with SGDrive's 6 query tokens appended to the vocabulary; what was "
                  "loaded, grown, ignored and new goes to init_weights.json in --out");
  cmd->add_option("--vision-data", options->vision_data,
                  "Data set whose --split images the vision pretraining trains on, when the config turns it on "
                  "(default: the config's vision_pretraining.world preset, generated into --out; without one, --data)");
  cmd->add_option("--split", options->split, "Split to train on")->capture_default_str();
  cmd->add_option("--eval-split", options->eval_split, "Split for the world-head evaluation after training")
      ->capture_default_str();
  cmd->add_flag("--resume", options->resume, "Continue the run in --out where it stopped");
  cmd->add_option("--threads", options->threads, "Sample building threads (0 = all cores)")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  cmd->add_option("--max-samples", options->max_samples, "Train (and evaluate) on N scenes only, evenly spaced over the split (0 = all)")
      ->check(CLI::Range(int64_t(0), int64_t(1) << 40));
  cmd->add_option("--stop-after", options->stop_after, "Stop each stage after N steps, as if killed (for tests)")
      ->check(CLI::Range(int64_t(0), int64_t(1) << 40));
  add_shard_optimizer(cmd, options->shard_optimizer);
  cmd->callback([options] { run_train_world(*options); });
}

void run_train_planner(const SGDrivePlannerOptions& options) {
  const SGDrivePlannerReport r = train_sgdrive_planner(options);
  if (!job_place().main()) return;  // in a distributed job rank 0 reports for all
  for (const auto& [split, c] : {std::pair{options.split, r.train_cache}, {options.eval_split, r.eval_cache}})
    if (c.scenes > 0)
      fmt::print("cache {}: {} scenes ({} computed now, {})\n", split, c.scenes, c.computed, format_duration(c.seconds));
  const PlannerTrainReport& p = r.planner;
  if (p.steps > p.start_step)
    fmt::print("trained the planner on {} scenes: steps {}..{} of {} in {} ({:.1f} ms/step), final loss {:.4f}\n",
               p.samples, p.start_step, p.steps, p.total_steps, format_duration(p.train_seconds),
               1e3 * p.train_seconds / double(p.steps - p.start_step), p.final_loss);
  if (p.eval_l1 >= 0) fmt::print("{}: L1 of sampled trajectories {:.4f}\n", options.eval_split, p.eval_l1);
  fmt::print("checkpoint {}\n", p.checkpoint);
}

void add_train_planner(CLI::App& train) {
  auto options = std::make_shared<SGDrivePlannerOptions>();
  CLI::App* cmd = train.add_subcommand(
      "planner", "SGDrive stage 2: cache the frozen stage-1 model's query states of every scene, then train the DiT "
                 "diffusion planner on them (ε-prediction, DDIM validation)");
  cmd->add_option("--world", options->world_run, "The stage-1 run folder (from `sgdrive train world`)")->required();
  cmd->add_option("--data", options->data, "Data set file")->required();
  cmd->add_option("--out", options->out, "Run folder: world.json, cache-<split>/, log.jsonl, checkpoints")->required();
  cmd->add_option("--config", options->config_path,
                  "Planner run JSON {planner_preset, planner, train, eval_batch}; default: the stage-1 config's "
                  "\"stage2\" section");
  cmd->add_option("--split", options->split, "Split to train on")->capture_default_str();
  cmd->add_option("--eval-split", options->eval_split, "Split for the validation L1 (cached too)")->capture_default_str();
  cmd->add_flag("--resume", options->resume, "Continue the caching and the run in --out where they stopped");
  cmd->add_flag("--fp16", options->fp16, "Store the cached query states as f16 (half the disk)");
  cmd->add_option("--threads", options->threads, "Query caching threads (0 = all cores)")->check(CLI::Range(0, 1024))->capture_default_str();
  cmd->add_option("--stop-after", options->stop_after, "Stop after N planner steps, as if killed (for tests)")
      ->check(CLI::Range(int64_t(0), int64_t(1) << 40));
  add_shard_optimizer(cmd, options->shard_optimizer);
  cmd->callback([options] { run_train_planner(*options); });
}

void run_train_rft(const RftOptions& options) {
  const RftReport r = train_rft(options);
  if (!job_place().main()) return;  // in a distributed job rank 0 reports for all
  fmt::print("metric caches of {} {} scenes in {}\n", r.scenes, options.split, format_duration(r.cache_seconds));
  if (r.steps > r.start_step)
    fmt::print("RL steps {}..{} of {} in {} ({:.1f} ms/step); rollout PDMS {:.4f} at the first step, {:.4f} at the last\n",
               r.start_step, r.steps, r.total_steps, format_duration(r.train_seconds),
               1e3 * r.train_seconds / double(r.steps - r.start_step), r.first_reward, r.final_reward);
  fmt::print("checkpoint {}\n", r.checkpoint);
}

void add_train_rft(CLI::App& train) {
  auto options = std::make_shared<RftOptions>();
  CLI::App* cmd = train.add_subcommand(
      "rft", "SGDrive stage 3: fine-tune the stage-2 planner with DiffGRPO, rewarded by the PDM score of 8 "
             "stochastic rollouts per scene, with a behaviour-cloning term on the frozen stage-2 planner");
  cmd->add_option("--planner", options->planner_run, "The stage-2 run folder (from `sgdrive train planner`)")->required();
  cmd->add_option("--data", options->data, "The data set the stage-2 run cached")->required();
  cmd->add_option("--out", options->out, "Run folder: world.json, planner.json, log.jsonl, checkpoints")->required();
  cmd->add_option("--config", options->config_path,
                  "RL run JSON {train, rft: {group_size, rollout_eta, rollout_min_std, rollout_noise_clip, step_discount, "
                  "log_prob_min_std, bc_weight}, reward_weights: {ego_progress, time_to_collision, comfort}}; default: the "
                  "stage-1 config's \"stage3\" section");
  cmd->add_option("--split", options->split, "Split to train on (the stage-2 run's cache-<split>)")->capture_default_str();
  cmd->add_option("--eval-split", options->eval_split,
                  "Held-out split whose PDMS is logged once an epoch (the stage-2 run's cache-<split>; skipped when "
                  "it has none; '' for none)")
      ->capture_default_str();
  cmd->add_flag("--resume", options->resume, "Continue the run in --out where it stopped");
  cmd->add_option("--threads", options->threads, "Metric caching and scoring threads (0 = all cores)")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  cmd->add_option("--stop-after", options->stop_after, "Stop after N steps, as if killed (for tests)")
      ->check(CLI::Range(int64_t(0), int64_t(1) << 40));
  add_shard_optimizer(cmd, options->shard_optimizer);
  cmd->callback([options] { run_train_rft(*options); });
}

}  // namespace

void add_train(CLI::App& app) {
  CLI::App* train = app.add_subcommand("train", "Train a model (ego-mlp, world, planner, rft)");
  train->require_subcommand(1);
  add_train_ego_mlp(*train);
  add_train_world(*train);
  add_train_planner(*train);
  add_train_rft(*train);
}

}  // namespace sgdrive::cli
