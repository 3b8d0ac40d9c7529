#include "train/world_run.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <filesystem>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/parallel.h"
#include "common/presets.h"
#include "common/progress.h"
#include "model/torch_threads.h"
#include "model/vlm/safetensors.h"
#include "model/vlm/weights.h"
#include "train/checkpoint.h"
#include "train/trainer.h"
#include "train/world_evaluation.h"
#include "train/world_train.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;
using world_model::SGDrive;

// §3: SGDrive adds its six query tokens to the InternVL3 tokenizer (the tiny one has them).
Tokenizer sgdrive_tokenizer(const std::string& name_or_path) {
  Tokenizer tokenizer = Tokenizer::load(name_or_path);
  tokenizer.add_special_tokens(sgdrive_added_tokens());
  return tokenizer;
}

// Examples of one stage: 1b the trajectory chats with query blocks; 1a the text-only trajectory
// chats and (with `qa`) every QA pair of the samples' frames.
std::vector<world_model::WorldExample> stage_examples(const std::vector<WorldSample>& samples,
                                                      const world_model::BatchFormat& format, bool qa) {
  std::vector<world_model::WorldExample> examples;
  for (const WorldSample& s : samples) {
    examples.push_back(world_model::trajectory_example(s, format));
    if (qa)
      for (size_t i = 0; i < s.qa.size(); ++i) examples.push_back(world_model::qa_example(s, i, format));
  }
  return examples;
}

StageReport train_stage(const std::string& name, const TrainConfig& train, SGDrive& model,
                        const std::vector<world_model::WorldExample>& examples,
                        const world_model::BatchFormat& format, bool world, const WorldTrainOptions& options,
                        const std::string& config_json) {
  const fs::path dir = fs::path(options.out) / name;
  const bool resume = has_checkpoint(dir.string());
  // The generator torch's checkpoint state holds, so a resumed run draws the same BCE subsets.
  torch::Generator generator = at::detail::getDefaultCPUGenerator();
  const BatchLoss loss = [&](const std::vector<int64_t>& indices) {
    std::vector<const world_model::WorldExample*> batch;
    for (int64_t i : indices) batch.push_back(&examples[size_t(i)]);
    const world_model::WorldBatch b = world_model::make_world_batch(batch, format, world);
    const world_model::Stage1Loss l = world_model::stage1_loss(*model, b, model->forward(b), generator, world);
    LossTerms terms{l.total, {}};
    if (l.text.defined()) terms.terms["text"] = l.text;
    const world_model::WorldLoss& w = l.world;
    const std::vector<std::pair<const char*, torch::Tensor>> world_terms = {
        {"occ", w.occ.total},          {"occ_future", w.occ_future.total},
        {"agent", w.agent.total},      {"agent_ce", w.agent.ce},
        {"agent_l1", w.agent.l1},      {"agent_future", w.agent_future.total},
        {"agent_future_ce", w.agent_future.ce}, {"agent_future_l1", w.agent_future.l1},
        {"goal", w.goal}};
    for (const auto& [key, t] : world_terms)
      if (t.defined()) terms.terms[key] = t;
    return terms;
  };
  const TrainRun run{dir.string(), config_json, resume, "train world " + name, options.stop_after};
  const TrainSummary s = train_model(train, *model, int64_t(examples.size()), loss, run);
  return {int64_t(examples.size()), s.start_step, s.steps, s.total_steps, s.seconds, s.final_terms};
}

// Starts each occupancy decoder that has a voxel prior at the per-voxel frequency of the train grids.
void start_at_voxel_prior(SGDrive& model, const std::vector<WorldSample>& samples,
                          const world_model::OccupancyLossConfig& loss) {
  const auto start = [&](world_model::OccupancyDecoder& decoder, OccupancyGrid WorldSample::*member) {
    if (!decoder || !decoder->voxel_prior.defined()) return;
    const std::vector<const OccupancyGrid*> grids = occupancy_grids(samples, member);
    const std::vector<int> counts = occupied_counts(grids);  // an Error when there are none
    const OccupancyGrid& first = *grids.front();
    set_voxel_prior(*decoder, torch::tensor(counts).view({first.nx, first.ny, first.nz}), int64_t(grids.size()), loss);
  };
  start(model->heads->occ, &WorldSample::occupancy);
  start(model->heads->occ_future, &WorldSample::occupancy_future);
}

}  // namespace

void read_config(ConfigReader& reader, WorldRunConfig& config) {
  reader.get("vlm", config.vlm);
  reader.get("world_model", config.world_model);
  reader.get("tokenizer", config.tokenizer);
  reader.get("init_weights", config.init_weights);
  reader.section("tiling", config.tiling);
  reader.section("features", config.features);
  reader.get("qa", config.qa);
  reader.get("run_stage1a", config.run_stage1a);
  reader.section("stage1a", config.stage1a);
  reader.section("stage1b", config.stage1b);
  reader.get("stage2", config.stage2);
  reader.get("stage3", config.stage3);
  reader.finish();
}

WorldRunConfig parse_world_run_config(const std::string& text, const std::string& where) {
  const nlohmann::json json = parse_json(text, where);
  require(json.is_object(), "{}: expected a JSON object", where);
  require(!(json.contains("features") && json["features"].is_object() && json["features"].contains("queries")),
          "{}: features.queries comes from the world model config; set the counts there", where);
  WorldRunConfig c;
  ConfigReader reader(json, where);
  read_config(reader, c);
  c.vlm_config = vlm::load_vlm_config(c.vlm);
  c.world_config = world_model::load_world_model_config(c.world_model);
  c.features.queries = c.world_config.queries;
  require(c.tiling.tile_size == c.vlm_config.vision.image_size, "{}: tiling.tile_size {} is not the vision tower's {}",
          where, c.tiling.tile_size, c.vlm_config.vision.image_size);
  const world_model::OccupancyDecoderConfig& occ = c.world_config.occupancy;
  const OccupancyGridConfig& grid = c.features.occupancy;
  require(grid.nx() == occ.out_x && grid.ny() == occ.out_y && grid.nz() == occ.out_z,
          "{}: features.occupancy is a {}×{}×{} grid, the world model decodes {}×{}×{}", where, grid.nx(), grid.ny(),
          grid.nz(), occ.out_x, occ.out_y, occ.out_z);
  return c;
}

std::string world_run_config_text(const std::string& name_or_path, std::string& where) {
  const PresetJson preset = load_preset_json("sgdrive", name_or_path, "SGDrive run config");
  where = preset.where;
  return preset.json.dump(2) + "\n";
}

std::vector<WorldSample> load_world_samples(const Dataset& data, const std::string& split,
                                            const FeatureConfig& features, int threads, int64_t max_samples) {
  std::vector<std::string> tokens = data.scene_tokens(split);
  require(!tokens.empty(), "{}: split '{}' has no scenes", data.path(), split);
  if (max_samples > 0 && int64_t(tokens.size()) > max_samples) {
    // Evenly spaced over the split: its first scenes are consecutive windows of one log, nearly
    // the same inputs with different targets.
    std::vector<std::string> spread;
    for (int64_t i = 0; i < max_samples; ++i) spread.push_back(tokens[size_t(i * int64_t(tokens.size()) / max_samples)]);
    tokens = std::move(spread);
  }
  std::vector<WorldSample> samples(tokens.size());
  Progress progress("samples " + split, tokens.size(), "scenes");
  parallel_for(tokens.size(), resolve_threads(threads), [&](size_t i) {
    samples[i] = build_world_sample(load_world_sample_scene(data, tokens[i], features), features);
    progress.advance();
  });
  progress.finish();
  return samples;
}

SGDrive make_sgdrive(const WorldRunConfig& config) {
  torch::manual_seed(config.stage1b.seed);  // the world-query banks, encoder and heads (§4.2 init)
  SGDrive model(config.vlm_config, config.world_config);
  vlm::init_weights(*model->vlm, config.stage1b.seed);
  if (!config.init_weights.empty()) {
    const vlm::LoadReport report = vlm::load_weights(*model->vlm, vlm::Checkpoint::open(config.init_weights));
    spdlog::info("{}: loaded {} VLM tensors", config.init_weights, report.loaded.size());
  }
  return model;
}

world_model::BatchFormat batch_format(const WorldRunConfig& config, const Tokenizer& tokenizer, bool queries) {
  require(tokenizer.vocab_size() <= config.vlm_config.llm.vocab_size,
          "tokenizer '{}' has {} ids, more than the LLM's vocabulary of {}", config.tokenizer, tokenizer.vocab_size(),
          config.vlm_config.llm.vocab_size);
  world_model::BatchFormat format;
  format.tokenizer = &tokenizer;
  format.tiling = config.tiling;
  format.tokens_per_tile = config.vlm_config.tokens_per_tile();
  format.queries = queries ? config.world_config.queries : QueryCounts{0, 0, 0, false};
  return format;
}

WorldRun load_world_run(const std::string& run_dir) {
  const std::string config_path = (fs::path(run_dir) / "config.json").string();
  WorldRunConfig config = parse_world_run_config(read_file(config_path), config_path);
  WorldRun run{config, sgdrive_tokenizer(config.tokenizer), make_sgdrive(config)};
  load_model_weights(latest_checkpoint((fs::path(run_dir) / "stage1b").string()), *run.model);
  run.model->eval();
  return run;
}

WorldTrainReport train_world(const WorldTrainOptions& options) {
  // The configuration: on resume the run's own (a different --config is an error), else --config.
  const std::string run_config_path = (fs::path(options.out) / "config.json").string();
  std::string where = run_config_path, config_json;
  if (options.resume && fs::exists(run_config_path)) {
    config_json = read_file(run_config_path);
  } else {
    require(!fs::exists(run_config_path), "{}: already holds a stage-1 run; pass --resume or choose another folder",
            options.out);
    config_json = world_run_config_text(options.config, where);
  }
  const WorldRunConfig config = parse_world_run_config(config_json, where);
  fs::create_directories(options.out);
  if (!fs::exists(run_config_path)) write_file_atomic(run_config_path, config_json);

  use_one_intra_op_thread();
  WorldTrainReport report;
  const auto load_start = std::chrono::steady_clock::now();
  const Dataset dataset(options.data);
  const std::vector<WorldSample> samples =
      load_world_samples(dataset, options.split, config.features, options.threads, options.max_samples);
  report.samples = int64_t(samples.size());
  report.load_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - load_start).count();

  const Tokenizer tokenizer = sgdrive_tokenizer(config.tokenizer);
  SGDrive model = make_sgdrive(config);
  // Stage 1a, unless skipped; stage 1b starts from its final weights (or resumes its own run).
  const bool resume_1b = has_checkpoint((fs::path(options.out) / "stage1b").string());
  if (config.run_stage1a && !resume_1b) {
    const world_model::BatchFormat format = batch_format(config, tokenizer, false);
    report.stage1a = train_stage("stage1a", config.stage1a, model, stage_examples(samples, format, config.qa), format,
                                 false, options, config_json);
    if (report.stage1a.steps < report.stage1a.total_steps) return report;  // stopped by stop_after
  }
  const world_model::BatchFormat format = batch_format(config, tokenizer, true);
  if (!resume_1b) start_at_voxel_prior(model, samples, config.world_config.occupancy_loss);
  report.stage1b = train_stage("stage1b", config.stage1b, model, stage_examples(samples, format, false), format, true,
                               options, config_json);
  report.checkpoint = latest_checkpoint((fs::path(options.out) / "stage1b").string());
  report.complete = report.stage1b.steps == report.stage1b.total_steps;
  const std::vector<std::string> splits = dataset.splits();
  if (report.complete && !options.eval_split.empty() &&
      std::find(splits.begin(), splits.end(), options.eval_split) != splits.end()) {
    std::vector<Vec2> goals;
    for (const WorldSample& s : samples) goals.push_back(s.goal);
    model->eval();
    const std::vector<WorldSample> eval_samples =
        load_world_samples(dataset, options.eval_split, config.features, options.threads, options.max_samples);
    report.evaluation =
        evaluate_world(*model, eval_samples, format, prior_prediction(samples, mean_goal(goals)), config.stage1b.batch_size);
    write_file_atomic((fs::path(options.out) / ("eval-" + options.eval_split + ".json")).string(),
                      nlohmann::json(report.evaluation).dump(2) + "\n");
  }
  return report;
}

}  // namespace sgdrive
