#include "train/sgdrive_agent.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <filesystem>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/parallel.h"
#include "common/progress.h"
#include "common/rng.h"
#include "features/ego_inputs.h"
#include "features/prompt.h"
#include "model/planner/sgdrive_planner.h"
#include "model/torch_threads.h"
#include "train/checkpoint.h"
#include "train/query_cache.h"
#include "train/stage_runs.h"
#include "train/world_run.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;
using world_model::WorldBatch;
using world_model::WorldExample;

torch::Tensor row_tensor(const float* values, int64_t n) { return torch::from_blob(const_cast<float*>(values), {1, n}).clone(); }

// The samples' trajectory chats with the run's query blocks (§2.5) as one batch; a sample built from
// history alone has no answer, so its chat ends at the assistant header.
WorldBatch prompt_batch(const WorldRun& world, const std::vector<const WorldSample*>& samples) {
  const world_model::BatchFormat format = batch_format(world.config, world.tokenizer, true);
  std::vector<WorldExample> examples;
  for (const WorldSample* s : samples) examples.push_back(world_model::trajectory_example(*s, format));
  std::vector<const WorldExample*> batch;
  for (const WorldExample& e : examples) batch.push_back(&e);
  return world_model::make_world_batch(batch, format, false);
}

// §10 steps 1–4 for a batch of samples: the query states of the frozen stage-1 model.
world_model::QueryStates query_states(WorldRun& world, const std::vector<const WorldSample*>& samples) {
  return world.model->forward(prompt_batch(world, samples)).states;
}

// A Scene holding only what an agent may see: the 4 history frames, poses relative to the current one.
Scene history_scene(const AgentInput& input) {
  Scene scene;
  scene.metadata.token = input.token;
  for (int i = 0; i < Scene::kNumHistoryFrames; ++i) {
    Frame f;
    const AgentEgoStatus& e = input.ego[size_t(i)];
    f.ego.pose = e.pose;
    f.ego.velocity = e.velocity;
    f.ego.acceleration = e.acceleration;
    f.command = command_from_one_hot(e.command);
    if (size_t(i) < input.sensors.size()) f.sensors = input.sensors[size_t(i)];
    scene.frames.push_back(std::move(f));
  }
  return scene;
}

// The camera frames the stage-1 features read: the last num_frames history frames.
SensorRequest world_sensors(const FeatureConfig& f) {
  SensorRequest request{{f.camera}, false, {}};
  for (int k = Scene::kNumHistoryFrames - f.num_frames; k < Scene::kNumHistoryFrames; ++k) request.frames.push_back(k);
  return request;
}

class SGDriveAgent : public Agent {
 public:
  SGDriveAgent(WorldRun world, planner::SGDrivePlanner planner) : world_(std::move(world)), planner_(std::move(planner)) {
    planner_->eval();
  }
  std::string name() const override { return "sgdrive"; }
  SensorRequest sensors() const override { return world_sensors(world_.config.features); }
  Trajectory plan(const AgentInput& input) const override {
    torch::NoGradGuard no_grad;
    const WorldSample sample = world_inputs(history_scene(input), world_.config.features);
    planner::PlannerInputs inputs{query_states(world_, {&sample}), row_tensor(sample.status.data(), kPlannerStatusDim),
                                  row_tensor(sample.history.data(), kHistoryDim)};
    at::Generator generator = at::detail::createCPUGenerator(hash_string(input.token));
    const torch::Tensor normalized = planner_->sample(inputs, generator).contiguous();
    const float* v = normalized.data_ptr<float>();
    return denormalize_trajectory(std::vector<float>(v, v + normalized.numel()));
  }

 private:
  mutable WorldRun world_;
  mutable planner::SGDrivePlanner planner_;
};

// §2.5 / Table 3: the trajectory the stage-1 model writes as its answer, parsed from the text. The
// prompt is the one stage 1b trained on, up to the assistant header; decoding is greedy.
class SGDriveTextAgent : public Agent {
 public:
  explicit SGDriveTextAgent(WorldRun world) : world_(std::move(world)) {
    const std::optional<int32_t> end = world_.tokenizer.token_to_id("<|im_end|>");
    require(end.has_value(), "the stage-1 tokenizer has no <|im_end|>");
    stop_ids_ = {*end};
    // No answer longer than the widest well-formed one (every number 7 characters wide) can
    // parse, so decoding stops there: an untrained model would otherwise ramble to any limit.
    Trajectory widest;
    widest.poses.assign(8, SE2(-999.99, -999.99, -9.99));  // §2.6: the 8 poses the parser expects
    max_answer_tokens_ = int(world_.tokenizer.encode(trajectory_answer(widest) + "<|im_end|>").size());
  }
  std::string name() const override { return "sgdrive_text"; }
  SensorRequest sensors() const override { return world_sensors(world_.config.features); }
  Trajectory plan(const AgentInput& input) const override {
    torch::NoGradGuard no_grad;
    const WorldSample sample = world_inputs(history_scene(input), world_.config.features);
    const WorldBatch prompt = prompt_batch(world_, {&sample});
    auto text_of = [&](const std::vector<int64_t>& tokens) {
      return world_.tokenizer.decode(std::vector<int32_t>(tokens.begin(), tokens.end()), true);
    };
    // Decoding ends with the first complete answer, or as soon as the text can no longer become one.
    const auto still_open = [&](const std::vector<int64_t>& tokens) {
      const ParsedTrajectory p = parse_trajectory_answer(text_of(tokens));
      return !p.ok && p.incomplete;
    };
    const std::string text =
        text_of(world_model::generate_answer(*world_.model, prompt, max_answer_tokens_, stop_ids_, still_open));
    const ParsedTrajectory parsed = parse_trajectory_answer(text);
    constexpr size_t kShownCharacters = 160;
    require(parsed.ok, "scene {}: the generated answer holds no trajectory ({}): '{}{}'", input.token, parsed.error,
            text.substr(0, kShownCharacters), text.size() > kShownCharacters ? "…" : "");
    return parsed.trajectory;
  }

 private:
  mutable WorldRun world_;
  std::vector<int64_t> stop_ids_;
  int max_answer_tokens_ = 0;
};

}  // namespace

CacheReport cache_query_states(const std::string& world_run, const std::string& data, const std::string& split,
                               const std::string& out, int threads, bool fp16) {
  const auto start = std::chrono::steady_clock::now();
  // Scenes run on parallel threads, as the evaluator plans them (twice the throughput of batches),
  // and one at a time, as the agent sees them: no padding, the very states of inference.
  use_one_intra_op_thread();
  WorldRun world = load_world_run(world_run);
  const Dataset dataset(data);
  QueryCacheWriter writer(out, {fp16, 256});
  std::vector<std::string> todo;
  for (const std::string& token : dataset.scene_tokens(split))
    if (!writer.contains(token)) todo.push_back(token);
  CacheReport report;
  // Samples are built and run in chunks, so memory holds one chunk's images and LiDAR grids.
  const size_t chunk = 32;
  Progress progress("cache " + split, todo.size(), "scenes");
  for (size_t begin = 0; begin < todo.size(); begin += chunk) {
    const size_t end = std::min(todo.size(), begin + chunk);
    std::vector<WorldSample> samples(end - begin);
    std::vector<world_model::QueryStates> states(samples.size());
    parallel_for(samples.size(), resolve_threads(threads), [&](size_t i) {
      torch::NoGradGuard no_grad;  // per thread: grad mode is thread-local
      const std::string& token = todo[begin + i];
      samples[i] = build_world_sample(load_world_sample_scene(dataset, token, world.config.features), world.config.features);
      states[i] = query_states(world, {&samples[i]});
      progress.advance();
    });
    for (size_t i = 0; i < samples.size(); ++i) {
      const WorldSample& s = samples[i];
      writer.add(s.token, states[i], row_tensor(s.status.data(), kPlannerStatusDim)[0],
                 row_tensor(s.history.data(), kHistoryDim)[0],
                 row_tensor(s.future_normalized.data(), int64_t(s.future_normalized.size())).reshape({-1, 3}));
      ++report.computed;
    }
  }
  writer.finish();
  progress.finish();
  report.scenes = writer.size();
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

SGDrivePlannerReport train_sgdrive_planner(const SGDrivePlannerOptions& options) {
  link_world_run(options.out, options.world_run);
  const std::string config_path =
      stage_config_path(options.config_path, options.out, options.world_run, "stage2", /*optional=*/false);
  SGDrivePlannerReport report;
  const std::string train_cache = (fs::path(options.out) / ("cache-" + options.split)).string();
  report.train_cache = cache_query_states(options.world_run, options.data, options.split, train_cache, options.threads,
                                          options.fp16);
  std::string eval_cache;
  const std::vector<std::string> splits = Dataset(options.data).splits();
  if (!options.eval_split.empty() && std::find(splits.begin(), splits.end(), options.eval_split) != splits.end()) {
    eval_cache = (fs::path(options.out) / ("cache-" + options.eval_split)).string();
    report.eval_cache = cache_query_states(options.world_run, options.data, options.eval_split, eval_cache,
                                           options.threads, options.fp16);
  }
  PlannerTrainOptions train;
  train.cache = train_cache;
  train.eval_cache = eval_cache;
  train.out = options.out;
  train.config_path = config_path;
  train.resume = options.resume && has_checkpoint(options.out);  // a run killed while caching starts fresh
  train.stop_after = options.stop_after;
  report.planner = train_planner(train);
  return report;
}

std::unique_ptr<Agent> load_sgdrive_agent(const std::string& planner_run) {
  use_one_intra_op_thread();  // the evaluator plans scenes on parallel threads
  WorldRun world = load_world_run(world_run_of(planner_run));
  const std::string checkpoint = latest_checkpoint(planner_run);
  planner::SGDrivePlanner planner(run_planner_config(checkpoint_config(checkpoint), checkpoint + "/config.json"));
  load_model_weights(checkpoint, *planner);
  return std::make_unique<SGDriveAgent>(std::move(world), std::move(planner));
}

std::unique_ptr<Agent> load_sgdrive_text_agent(const std::string& world_run) {
  use_one_intra_op_thread();  // the evaluator plans scenes on parallel threads
  return std::make_unique<SGDriveTextAgent>(load_world_run(world_run));
}

}  // namespace sgdrive
