#include "train/planner_run.h"

#include <algorithm>
#include <cmath>

#include "common/atomic_file.h"
#include "common/error.h"
#include "features/ego_inputs.h"
#include "model/planner/sgdrive_planner.h"
#include "model/torch_threads.h"
#include "train/checkpoint.h"
#include "train/query_cache.h"
#include "train/trainer.h"

namespace sgdrive {

namespace {

using planner::SGDrivePlanner;

// The cache must hold what the planner reads (§8.1): its width, vectors and condition groups.
void check_cache_fits(const QueryCache& cache, const planner::PlannerConfig& c) {
  const QueryCacheLayout& l = cache.layout();
  require(l.width == c.cond_dim, "{}: query states are {} wide, planner.cond_dim is {}", cache.dir(), l.width,
          c.cond_dim);
  require(l.status_dim == c.status_dim && l.history_dim == c.history_dim && l.poses == c.poses,
          "{}: status / history / poses are {} / {} / {}, the planner expects {} / {} / {}", cache.dir(), l.status_dim,
          l.history_dim, l.poses, c.status_dim, c.history_dim, c.poses);
  for (world_model::QueryGroup g : c.condition_groups)
    require(l.tokens[int(g)] > 0, "{}: holds no query group '{}', which planner.condition_groups names", cache.dir(),
            world_model::query_group_name(g));
  require(cache.size() > 0, "{}: the cache holds no scenes", cache.dir());
}

// Mean L1 over the cache's scenes, poses and (x, y, ψ) after denormalising (§2.6).
double sampled_l1(SGDrivePlanner& model, const QueryCache& cache, int batch_size, uint64_t seed) {
  double sum = 0;
  int64_t values = 0;
  sample_cache(model, cache, batch_size, seed, [&](int64_t, const CachedBatch& batch, const torch::Tensor& predicted) {
    for (int64_t i = 0; i < predicted.size(0); ++i) {
      auto flat = [&](const torch::Tensor& t) {
        const torch::Tensor row = t[i].contiguous();
        return std::vector<float>(row.data_ptr<float>(), row.data_ptr<float>() + row.numel());
      };
      const Trajectory p = denormalize_trajectory(flat(predicted)), g = denormalize_trajectory(flat(batch.future));
      for (size_t k = 0; k < p.poses.size(); ++k) {
        sum += std::abs(p.poses[k].x - g.poses[k].x) + std::abs(p.poses[k].y - g.poses[k].y) +
               std::abs(p.poses[k].heading - g.poses[k].heading);
        values += 3;
      }
    }
  });
  return sum / double(values);
}

}  // namespace

void read_planner(ConfigReader& reader, planner::PlannerConfig& config) {
  std::string preset;
  reader.get("planner_preset", preset);
  if (!preset.empty()) config = planner::load_planner_config(preset);
  reader.section("planner", config);
}

planner::PlannerConfig run_planner_config(const std::string& text, const std::string& where) {
  const nlohmann::json json = parse_json(text, where);
  require(json.is_object(), "{}: expected a JSON object", where);
  nlohmann::json planner_fields = nlohmann::json::object();
  for (const char* key : {"planner_preset", "planner"})
    if (json.contains(key)) planner_fields[key] = json[key];
  planner::PlannerConfig config = PlannerRunConfig{}.planner;
  ConfigReader reader(planner_fields, where);
  read_planner(reader, config);
  reader.finish();
  return config;
}

void read_config(ConfigReader& reader, PlannerRunConfig& config) {
  read_planner(reader, config.planner);
  reader.section("train", config.train);
  reader.get("eval_batch", config.eval_batch, 1, 1 << 16);
  reader.finish();
}

PlannerRunConfig parse_planner_run_config(const std::string& text, const std::string& where) {
  const nlohmann::json json = parse_json(text, where);
  PlannerRunConfig config;
  ConfigReader reader(json, where);
  read_config(reader, config);
  return config;
}

PlannerTrainReport train_planner(const PlannerTrainOptions& options) {
  const RunConfigText config_text = run_config_text(options.config_path, options.resume, options.out, "default planner config");
  const PlannerRunConfig config = parse_planner_run_config(config_text.json, config_text.where);
  use_one_intra_op_thread();

  const QueryCache cache(options.cache);
  check_cache_fits(cache, config.planner);
  std::unique_ptr<QueryCache> eval_cache;
  if (!options.eval_cache.empty()) {
    eval_cache = std::make_unique<QueryCache>(options.eval_cache);
    check_cache_fits(*eval_cache, config.planner);
  }

  torch::manual_seed(config.train.seed);  // initial weights; a resumed run overwrites them
  SGDrivePlanner model(config.planner);
  const BatchLoss loss = [&](const MicroBatch& micro) {
    const CachedBatch batch = cache.batch(micro.local());
    const planner::PlannerLoss l =
        model->loss(batch.inputs, batch.future, {micro.rows.begin, int64_t(micro.samples.size())});
    LossTerms terms{l.total, {{"epsilon", l.epsilon}}};
    if (l.prior.defined()) terms.terms["prior_l1"] = l.prior;
    return terms;
  };
  Evaluation evaluate;
  if (eval_cache)
    evaluate = [&] {
      return std::map<std::string, double>{
          {"l1", sampled_l1(model, *eval_cache, config.eval_batch, config.train.seed)}};
    };
  TrainRun run{options.out, config_text.json, options.resume, "train planner", options.stop_after, options.shard_optimizer};
  const TrainSummary summary = train_model(config.train, *model, cache.size(), loss, run, evaluate);

  PlannerTrainReport report;
  report.samples = cache.size();
  report.start_step = summary.start_step;
  report.steps = summary.steps;
  report.total_steps = summary.total_steps;
  report.train_seconds = summary.seconds;
  report.final_loss = summary.final_loss;
  report.checkpoint = summary.checkpoint;
  if (eval_cache) {
    model->eval();
    report.eval_l1 = evaluate().at("l1");
  }
  return report;
}

}  // namespace sgdrive
