#include "train/rft_run.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>

#include "common/config.h"
#include "common/error.h"
#include "common/parallel.h"
#include "common/progress.h"
#include "features/ego_inputs.h"
#include "metrics/metric_cache.h"
#include "metrics/pdm_closed.h"
#include "metrics/scorer.h"
#include "model/planner/diff_grpo.h"
#include "model/torch_threads.h"
#include "scene/dataset.h"
#include "train/checkpoint.h"
#include "train/planner_run.h"
#include "train/process_group.h"
#include "train/query_cache.h"
#include "train/stage_runs.h"
#include "train/trainer.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;
using planner::DiffGrpoConfig;
using planner::SGDrivePlanner;

// §9.4: AdamW lr 1e-4, β = (0.9, 0.95), weight decay 1e-4, cosine to 0 over 10 epochs without
// warm-up, 8 scenes per step (ReCogDrive's per-GPU batch); the reward weights of NAVSIM's
// train-time scorer. The planner is the stage-2 run's, copied into the run config.
struct RftRunConfig {
  planner::PlannerConfig planner;
  TrainConfig train = [] {
    TrainConfig t;
    t.epochs = 10;
    t.batch_size = 8;
    t.lr = 1e-4;
    t.min_lr = 0;
    t.weight_decay = 1e-4;
    t.beta1 = 0.9;
    t.beta2 = 0.95;
    t.log_interval = 10;
    return t;
  }();
  DiffGrpoConfig grpo;
  PdmWeights reward = {10, 5, 2};
};

void read_grpo(ConfigReader& r, DiffGrpoConfig& c) {
  r.get("group_size", c.group_size, 2, 1024);
  r.get("rollout_eta", c.rollout.eta, 0.0, 1.0);
  r.get("rollout_min_std", c.rollout.min_std, 0.0, 1.0);
  r.get("rollout_noise_clip", c.rollout.noise_clip, 0.0, 100.0);
  r.get("step_discount", c.step_discount, 0.0, 1.0);
  r.get("log_prob_min_std", c.log_prob_min_std, 1e-6, 10.0);
  r.get("bc_weight", c.bc_weight, 0.0, 1e3);
  r.finish();
}

void read_reward_weights(ConfigReader& r, PdmWeights& w) {
  r.get("ego_progress", w.ego_progress, 0.0, 1e3);
  r.get("time_to_collision", w.time_to_collision, 0.0, 1e3);
  r.get("comfort", w.comfort, 0.0, 1e3);
  r.finish();
  require(w.ego_progress + w.time_to_collision + w.comfort > 0, "{}: the reward weights are all 0", r.where());
}

RftRunConfig parse_rft_config(const std::string& text, const std::string& where) {
  ConfigReader reader(parse_json(text, where), where);
  RftRunConfig c;
  read_planner(reader, c.planner);
  reader.section("train", c.train);
  ConfigReader grpo = reader.child("rft");
  read_grpo(grpo, c.grpo);
  ConfigReader weights = reader.child("reward_weights");
  read_reward_weights(weights, c.reward);
  reader.finish();
  return c;
}

}  // namespace

void check_rft_config(const std::string& text, const std::string& where) { parse_rft_config(text, where); }

namespace {

// The run config: the stage-3 file (or the stage-1 run's "stage3" section) with the stage-2 run's
// planner fields, which the file may repeat but not change.
std::string rft_config_json(const RftOptions& o, const std::string& world_run, std::string& where) {
  where = stage_config_path(o.config_path, o.out, world_run, "stage3", /*optional=*/true);
  nlohmann::json json = read_json_file(where);
  require(json.is_object(), "{}: expected a JSON object", where);
  const std::string stage2_checkpoint = latest_checkpoint(o.planner_run);
  const std::string stage2_where = stage2_checkpoint + "/config.json";
  const nlohmann::json stage2 = parse_json(checkpoint_config(stage2_checkpoint), stage2_where);
  for (const char* key : {"planner_preset", "planner"}) {
    require(!json.contains(key) || (stage2.contains(key) && json[key] == stage2[key]),
            "{}: field '{}' differs from the stage-2 run's ({}); the planner is that run's", where, key, stage2_where);
    if (stage2.contains(key)) json[key] = stage2[key];
  }
  return json.dump(2) + "\n";
}

// The reward's metric cache of every scene of the query cache (§9.4: the scene's metric cache,
// with PDM-Closed's reference for EP), in the query cache's order.
std::vector<MetricCache> reward_caches(const Dataset& data, const std::vector<std::string>& tokens, int threads) {
  std::vector<MetricCache> caches(tokens.size());
  Progress progress("metric caches", tokens.size(), "scenes");
  parallel_for(tokens.size(), threads, [&](size_t i) {
    const Scene scene = data.scene(tokens[i]);
    caches[i] = build_metric_cache(scene, NavsimVersion::v1);
    add_pdm_closed_reference(scene, caches[i]);
    progress.advance();
  });
  progress.finish();
  return caches;
}

planner::PlannerInputs repeat_each(const planner::PlannerInputs& in, int64_t times) {
  planner::PlannerInputs out;
  for (size_t g = 0; g < in.states.groups.size(); ++g)
    if (in.states.groups[g].defined()) out.states.groups[g] = in.states.groups[g].repeat_interleave(times, 0);
  out.status = in.status.repeat_interleave(times, 0);
  out.history = in.history.repeat_interleave(times, 0);
  return out;
}

struct Rewards {
  torch::Tensor reward;  // [B, G] the PDM score with the reward weights
  torch::Tensor pdms;    // [B, G] with the evaluation weights
};

// Scores the G rollouts of each scene (rows b·G … b·G + G − 1 of `trajectories`, normalised
// [B·G, poses, 3]) against the scene's metric cache, scenes in parallel.
Rewards score_rollouts(const torch::Tensor& trajectories, const std::vector<const MetricCache*>& caches, int group,
                       const PdmWeights& weights, int threads) {
  const torch::Tensor rows = trajectories.contiguous().flatten(1);
  const int64_t b = int64_t(caches.size()), width = rows.size(1);
  std::vector<float> reward(b * group), pdms(b * group);
  parallel_for(size_t(b), threads, [&](size_t s) {
    std::vector<Trajectory> proposals;
    for (int j = 0; j < group; ++j) {
      const float* row = rows[int64_t(s) * group + j].data_ptr<float>();
      proposals.push_back(denormalize_trajectory(std::vector<float>(row, row + width)));
    }
    const PdmResult result = score_proposals(*caches[s], proposals);
    for (int j = 0; j < group; ++j) {
      reward[s * group + j] = float(pdm_score(result.proposals[j].sub, weights));
      pdms[s * group + j] = float(result.proposals[j].score);
    }
  });
  return {torch::tensor(reward).view({b, group}), torch::tensor(pdms).view({b, group})};
}

// The policy's mean PDMS on the held-out scenes: one sampled plan per scene, from a generator of
// its own (the run's stays as it was), scored with the evaluation weights.
double held_out_pdms(SGDrivePlanner& policy, const QueryCache& cache, const std::vector<MetricCache>& metric_caches,
                     uint64_t seed, int threads) {
  double sum = 0;
  sample_cache(policy, cache, 64, seed, [&](int64_t first, const CachedBatch&, const torch::Tensor& plans) {
    std::vector<const MetricCache*> caches;
    for (int64_t i = 0; i < plans.size(0); ++i) caches.push_back(&metric_caches[size_t(first + i)]);
    sum += score_rollouts(plans, caches, 1, PdmWeights{}, threads).pdms.sum().item<double>();
  });
  return sum / double(cache.size());
}

}  // namespace

RftReport train_rft(const RftOptions& options) {
  use_one_intra_op_thread();
  ProcessGroup& group = ProcessGroup::world();
  const std::string world_run = world_run_of(options.planner_run);
  std::string where, config_json;
  // Writes the run's files where they are missing, reads them otherwise: rank 0 first, then the others.
  group.main_first([&] {
    fs::create_directories(options.out);
    config_json = rft_config_json(options, world_run, where);
    link_world_run(options.out, world_run);  // the agent of RUN3 reads the same VLM as RUN2's
    link_run(options.out, "planner.json", "planner_run", options.planner_run);  // a rerun starts from the same one
  });
  const RftRunConfig config = parse_rft_config(config_json, where);

  const QueryCache cache((fs::path(options.planner_run) / ("cache-" + options.split)).string());
  RftReport report;
  report.scenes = cache.size();
  const auto cache_start = std::chrono::steady_clock::now();
  const std::vector<MetricCache> metric_caches = reward_caches(Dataset(options.data), cache.tokens(), options.threads);
  report.cache_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - cache_start).count();

  // The held-out scenes, scored by rank 0 alone (it evaluates).
  const fs::path eval_cache_dir = fs::path(options.planner_run) / ("cache-" + options.eval_split);
  std::unique_ptr<QueryCache> eval_cache;
  std::vector<MetricCache> eval_metric_caches;
  if (!options.eval_split.empty() && fs::exists(eval_cache_dir) && group.main()) {
    eval_cache = std::make_unique<QueryCache>(eval_cache_dir.string());
    eval_metric_caches = reward_caches(Dataset(options.data), eval_cache->tokens(), options.threads);
  }

  const std::string stage2 = latest_checkpoint(options.planner_run);
  SGDrivePlanner reference(config.planner);  // frozen, never updated (§9.4)
  load_model_weights(stage2, *reference);
  reference->eval();
  for (torch::Tensor& p : reference->parameters()) p.requires_grad_(false);
  torch::manual_seed(config.train.seed);
  SGDrivePlanner policy(config.planner);
  load_model_weights(stage2, *policy);  // a resumed run overwrites them with its checkpoint

  const DiffGrpoConfig& grpo = config.grpo;
  std::optional<double> first_reward;
  const BatchLoss loss = [&](const MicroBatch& micro) {
    const std::vector<int64_t> samples = micro.local();
    const CachedBatch batch = cache.batch(samples);
    at::Generator generator = at::detail::getDefaultCPUGenerator();  // a checkpoint restores it
    // Every chain draws its noise as the whole micro-batch's chain would (this rank's scenes' rows).
    const int64_t scenes = int64_t(micro.samples.size()), group_size = grpo.group_size;
    planner::SamplerOptions rollout = grpo.rollout, reference_rollout = grpo.rollout;
    rollout.rows = {micro.rows.begin * group_size, scenes * group_size};
    reference_rollout.rows = {micro.rows.begin, scenes};
    // G rollouts per scene from the current policy, scored by the PDM score (§9.4).
    const planner::PlannerContext grouped = policy->context(repeat_each(batch.inputs, group_size));
    const planner::DdimChain rollouts = policy->sample_chain(grouped, rollout, generator);
    std::vector<const MetricCache*> caches;
    for (int64_t s : samples) caches.push_back(&metric_caches[size_t(s)]);
    const Rewards r = score_rollouts(rollouts.result(), caches, grpo.group_size, config.reward, options.threads);
    const torch::Tensor advantages = planner::group_advantages(r.reward).flatten();
    // One chain per scene of the frozen stage-2 planner for the behaviour-cloning term.
    const planner::DdimChain reference_chain =
        reference->sample_chain(reference->context(batch.inputs), reference_rollout, generator);
    const planner::DiffGrpoLoss l = planner::diff_grpo_loss(
        planner::chain_log_probs(*policy, grouped, rollouts, grpo), advantages,
        planner::chain_log_probs(*policy, policy->context(batch.inputs), reference_chain, grpo), grpo);
    if (!first_reward) first_reward = group.mean({r.pdms.mean().item<double>()})[0];  // every rank's scenes
    return LossTerms{l.total,
                     {{"policy", l.policy}, {"bc", l.behaviour_cloning}, {"reward", r.reward.mean()}, {"pdms", r.pdms.mean()}}};
  };
  TrainRun run{options.out, config_json, options.resume && has_checkpoint(options.out), "train rft",
               options.stop_after, options.shard_optimizer};
  TrainConfig train = config.train;
  Evaluation evaluate;
  if (!options.eval_split.empty() && fs::exists(eval_cache_dir)) {
    // Once an epoch unless the config asks otherwise; the rank that evaluates holds the caches.
    if (train.eval_interval == 0) train.eval_interval = std::max<int64_t>(1, train.total_steps(cache.size()) /
                                                                                std::max<int64_t>(1, int64_t(train.epochs)));
    evaluate = [&] {
      return std::map<std::string, double>{
          {"pdms", held_out_pdms(policy, *eval_cache, eval_metric_caches, train.seed, options.threads)}};
    };
  }
  const TrainSummary summary = train_model(train, *policy, cache.size(), loss, run, evaluate);

  report.start_step = summary.start_step;
  report.steps = summary.steps;
  report.total_steps = summary.total_steps;
  report.train_seconds = summary.seconds;
  report.first_reward = first_reward.value_or(0);
  report.final_reward = summary.final_terms.count("pdms") ? summary.final_terms.at("pdms") : 0;
  report.checkpoint = summary.checkpoint;
  return report;
}

}  // namespace sgdrive
