#include "train/ego_mlp_run.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "agents/agent.h"
#include "common/atomic_file.h"
#include "common/error.h"
#include "common/parallel.h"
#include "common/progress.h"
#include "model/torch_threads.h"
#include "train/checkpoint.h"
#include "train/ego_mlp_train.h"
#include "train/trainer.h"

namespace sgdrive {

void read_config(ConfigReader& reader, EgoMlpRunConfig& config) {
  reader.section("model", config.model);
  reader.section("train", config.train);
  reader.finish();
}

EgoMlpRunConfig parse_ego_mlp_run_config(const std::string& text, const std::string& where) {
  const nlohmann::json json = parse_json(text, where);
  require(json.is_object(), "{}: expected a JSON object", where);
  EgoMlpRunConfig config;
  ConfigReader reader(json, where);
  read_config(reader, config);
  return config;
}

std::array<float, 8> ego_status_features(const AgentInput& input) {
  const AgentEgoStatus& now = input.current();
  const std::array<float, 4>& c = now.command;
  return {float(now.velocity.x), float(now.velocity.y), float(now.acceleration.x), float(now.acceleration.y),
          c[0], c[1], c[2], c[3]};
}

EgoMlpData load_ego_mlp_data(const Dataset& data, const std::string& split, int num_poses, int threads) {
  const std::vector<std::string> tokens = data.scene_tokens(split);
  require(!tokens.empty(), "{}: split '{}' has no scenes", data.path(), split);
  const int64_t n = int64_t(tokens.size());
  EgoMlpData out{torch::empty({n, kEgoStatusFeatures}), torch::empty({n, num_poses, 3})};
  float* x = out.features.data_ptr<float>();
  float* y = out.targets.data_ptr<float>();
  Progress progress("load " + split, tokens.size(), "scenes");
  parallel_for(tokens.size(), resolve_threads(threads), [&](size_t i) {
    const Scene scene = data.scene(tokens[i]);
    const std::array<float, 8> f = ego_status_features(agent_input(scene));
    std::copy(f.begin(), f.end(), x + i * kEgoStatusFeatures);
    const Trajectory future = scene.future_trajectory(num_poses);
    for (int k = 0; k < num_poses; ++k) {
      const SE2& p = future.poses[k];
      require(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.heading), "scene {}: future pose {} is not finite",
              tokens[i], k);
      float* row = y + (i * num_poses + k) * 3;
      row[0] = float(p.x), row[1] = float(p.y), row[2] = float(p.heading);
    }
    for (float v : f) require(std::isfinite(v), "scene {}: ego status is not finite", tokens[i]);
    progress.advance();
  });
  progress.finish();
  return out;
}

EgoMlpTrainReport train_ego_mlp(const EgoMlpTrainOptions& options) {
  const RunConfigText config_text = run_config_text(options.config_path, options.resume, options.out, "default ego-mlp config");
  const EgoMlpRunConfig config = parse_ego_mlp_run_config(config_text.json, config_text.where);
  use_one_intra_op_thread();

  EgoMlpTrainReport report;
  const auto load_start = std::chrono::steady_clock::now();
  const Dataset dataset(options.data);
  const EgoMlpData data = load_ego_mlp_data(dataset, options.split, config.model.num_poses, options.threads);
  report.samples = data.features.size(0);
  report.load_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - load_start).count();

  torch::manual_seed(config.train.seed);  // initial weights; a resumed run overwrites them
  EgoMlp model(config.model);
  const BatchLoss loss = [&](const MicroBatch& batch) {
    const torch::Tensor index = torch::tensor(batch.local(), torch::kLong);
    return LossTerms{ego_mlp_loss(model->forward(data.features.index_select(0, index)),
                                  data.targets.index_select(0, index)),
                     {}};
  };
  // Held-out L1 on the evaluation split, whole split in one batch (it is small: N × 8 floats).
  Evaluation evaluate;
  EgoMlpData eval_data;
  const std::vector<std::string> splits = dataset.splits();
  if (config.train.eval_interval > 0 && !options.eval_split.empty()) {
    if (std::find(splits.begin(), splits.end(), options.eval_split) != splits.end()) {
      eval_data = load_ego_mlp_data(dataset, options.eval_split, config.model.num_poses, options.threads);
      evaluate = [&] {
        torch::NoGradGuard no_grad;
        return std::map<std::string, double>{
            {options.eval_split + "_l1", ego_mlp_loss(model->forward(eval_data.features), eval_data.targets).item<double>()}};
      };
    } else {
      spdlog::warn("{}: no split '{}' to evaluate on", options.data, options.eval_split);
    }
  }
  TrainRun run{options.out, config_text.json, options.resume, "train ego-mlp", options.stop_after, options.shard_optimizer};
  const TrainSummary summary = train_model(config.train, *model, report.samples, loss, run, evaluate);
  if (evaluate) report.eval_loss = evaluate().begin()->second;
  report.start_step = summary.start_step;
  report.steps = summary.steps;
  report.total_steps = summary.total_steps;
  report.train_seconds = summary.seconds;
  report.final_loss = summary.final_loss;
  report.checkpoint = summary.checkpoint;
  return report;
}

}  // namespace sgdrive
