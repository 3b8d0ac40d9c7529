#include "train/stage1_run.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <numeric>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/parallel.h"
#include "common/presets.h"
#include "common/progress.h"
#include "model/torch_threads.h"
#include "model/vlm/safetensors.h"
#include "model/vlm/weights.h"
#include "model/world_model/image_object_head.h"
#include "train/checkpoint.h"
#include "train/planner_run.h"
#include "train/process_group.h"
#include "train/rft_run.h"
#include "train/trainer.h"
#include "train/stage1_evaluation.h"
#include "train/stage1_train.h"
#include "simworld/generate.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;
using world_model::SGDrive;

// At most `most` of `items`, evenly spaced over them (all when there are no more): a split's first
// scenes are consecutive windows of one log, nearly the same inputs with different targets.
template <typename T>
std::vector<T> evenly_spaced(const std::vector<T>& items, size_t most) {
  if (items.size() <= most) return items;
  std::vector<T> spread;
  for (size_t i = 0; i < most; ++i) spread.push_back(items[i * items.size() / most]);
  return spread;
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

// This rank's part of each micro-batch in the stage-1 losses (model/world_model/loss_share.h).
world_model::LossShare loss_share() {
  ProcessGroup& group = ProcessGroup::world();
  world_model::LossShare share;
  share.rank = group.rank();
  share.ranks = group.size();
  if (group.size() > 1) {
    share.sum_over_ranks = [&group](const std::vector<double>& v) { return group.sum(v); };
    share.gather = [&group](const std::vector<int64_t>& v) { return group.all_gather(v); };
  }
  return share;
}

StageReport train_stage(const std::string& name, const TrainConfig& train, SGDrive& model,
                        const std::vector<world_model::WorldExample>& examples,
                        const world_model::BatchFormat& format, bool world, const WorldTrainOptions& options,
                        const std::string& config_json) {
  const fs::path dir = fs::path(options.out) / name;
  const bool resume = has_checkpoint(dir.string());
  // The generator torch's checkpoint state holds, so a resumed run draws the same BCE subsets.
  torch::Generator generator = at::detail::getDefaultCPUGenerator();
  const world_model::LossShare share = loss_share();
  const BatchLoss loss = [&](const MicroBatch& micro) {
    std::vector<const world_model::WorldExample*> batch;
    for (int64_t i : micro.local()) batch.push_back(&examples[size_t(i)]);
    const world_model::WorldBatch b = world_model::make_world_batch(batch, format, world);
    const world_model::Stage1Loss l = world_model::stage1_loss(*model, b, model->forward(b), generator, world, share);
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
  const TrainRun run{dir.string(), config_json, resume, "train world " + name, options.stop_after,
                     options.shard_optimizer};
  const TrainSummary s = train_model(train, *model, int64_t(examples.size()), loss, run);
  return {int64_t(examples.size()), s.start_step, s.steps, s.total_steps, s.seconds, s.final_terms};
}

// What the vision pretraining trains: the VLM's tower and projector (shared with the model, so the
// stage's updates and checkpoints are theirs) and the read-out head: the model's own when its agent
// queries select tokens with it, else one discarded afterwards.
struct VisionPretrainer : torch::nn::Module {
  explicit VisionPretrainer(SGDrive& model) : vlm(*model->vlm) {
    register_module("vision_model", vlm.vision_model);
    register_module("mlp1", vlm.mlp1);
    head = register_module("head", model->image_objects ? model->image_objects
                                                        : world_model::ImageObjectHead(model->config().hidden));
  }
  vlm::InternVLImpl& vlm;
  world_model::ImageObjectHead head{nullptr};
};

// The pretraining head's output for examples[indices]: [images, tokens, ·].
world_model::ImageObjectPrediction predict_image_objects(VisionPretrainer& p,
                                                         const std::vector<ImageObjectExample>& examples,
                                                         const std::vector<int64_t>& indices,
                                                         const vlm::TilingConfig& tiling) {
  std::vector<torch::Tensor> tiles;
  for (int64_t i : indices) tiles.push_back(vlm::pixel_values(examples[size_t(i)].image, tiling));
  return p.head->forward(p.vlm.encode_images(torch::cat(tiles)));
}

// The head's cell calls on `examples` against their targets (image_object_scores).
std::map<std::string, double> evaluate_image_objects(VisionPretrainer& p, const std::vector<ImageObjectExample>& examples,
                                                     const vlm::TilingConfig& tiling, int64_t batch) {
  torch::NoGradGuard no_grad;
  std::vector<ImageObjects> truth, predicted;
  for (int64_t first = 0; first < int64_t(examples.size()); first += batch) {
    std::vector<int64_t> indices(size_t(std::min<int64_t>(batch, int64_t(examples.size()) - first)));
    std::iota(indices.begin(), indices.end(), first);
    const world_model::ImageObjectPrediction out = predict_image_objects(p, examples, indices, tiling);
    const torch::Tensor labels = out.logits.argmax(-1).to(torch::kInt32).contiguous();
    const torch::Tensor centres = out.centres.to(torch::kFloat32).contiguous();
    for (size_t k = 0; k < indices.size(); ++k) {
      const ImageObjects& t = examples[size_t(indices[k])].objects;
      const int* l = labels[int64_t(k)].data_ptr<int>();
      const float* c = centres[int64_t(k)].data_ptr<float>();
      predicted.push_back({t.columns, t.rows, std::vector<int>(l, l + t.labels.size()),
                           std::vector<float>(c, c + t.centres.size())});
      truth.push_back(t);
    }
  }
  return image_object_scores(truth, predicted);
}

// Trains the tower and projector on `examples`; once complete, scores the head on `eval_examples`
// (when given) into RUN/vision/eval-<split>.json.
StageReport pretrain_vision(const VisionPretrainingConfig& config, SGDrive& model,
                            const std::vector<ImageObjectExample>& examples, const vlm::TilingConfig& tiling,
                            const WorldTrainOptions& options, const std::string& config_json,
                            const std::vector<ImageObjectExample>* eval_examples,
                            std::map<std::string, double>& evaluation) {
  const fs::path dir = fs::path(options.out) / "vision";
  VisionPretrainer pretrainer(model);
  const world_model::LossShare share = loss_share();
  const BatchLoss loss = [&](const MicroBatch& micro) {
    const std::vector<int64_t> indices = micro.local();
    std::vector<torch::Tensor> labels, centres;
    for (int64_t i : indices) {
      const ImageObjects& cells = examples[size_t(i)].objects;
      labels.push_back(torch::tensor(std::vector<int64_t>(cells.labels.begin(), cells.labels.end())));
      centres.push_back(torch::tensor(cells.centres).view({-1, 2}));
    }
    const world_model::ImageObjectLoss l =
        world_model::image_object_loss(predict_image_objects(pretrainer, examples, indices, tiling),
                                       torch::stack(labels), torch::stack(centres), config.no_object_weight, share);
    return LossTerms{l.total, {{"ce", l.ce}, {"l1", l.l1}}};
  };
  const TrainRun run{dir.string(), config_json, has_checkpoint(dir.string()), "train world vision",
                     options.stop_after, options.shard_optimizer};
  const TrainSummary s = train_model(config.train, pretrainer, int64_t(examples.size()), loss, run);
  if (eval_examples && s.steps == s.total_steps && ProcessGroup::world().main()) {
    pretrainer.eval();
    evaluation = evaluate_image_objects(pretrainer, *eval_examples, tiling, config.train.batch_size);
    pretrainer.train();
    write_file_atomic((dir / ("eval-" + options.eval_split + ".json")).string(), nlohmann::json(evaluation).dump(2) + "\n");
  }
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

Tokenizer sgdrive_tokenizer(const std::string& name_or_path) {
  Tokenizer tokenizer = Tokenizer::load(name_or_path);
  tokenizer.add_special_tokens(sgdrive_added_tokens());  // none when it has them (the tiny one)
  return tokenizer;
}

void read_config(ConfigReader& reader, VisionPretrainingConfig& config) {
  reader.get("enabled", config.enabled);
  reader.get("world", config.world);
  reader.get("max_range_m", config.max_range_m, 0.0, 1000.0);
  reader.get("no_object_weight", config.no_object_weight, 0.0, 1.0);
  reader.section("train", config.train);
  reader.finish();
}

void read_config(ConfigReader& reader, WorldRunConfig& config) {
  reader.get("vlm", config.vlm);
  reader.get("world_model", config.world_model);
  reader.get("tokenizer", config.tokenizer);
  reader.get("init_weights", config.init_weights);
  reader.section("tiling", config.tiling);
  reader.section("features", config.features);
  reader.get("qa", config.qa);
  reader.section("vision_pretraining", config.vision_pretraining);
  reader.get("run_stage1a", config.run_stage1a);
  reader.section("stage1a", config.stage1a);
  reader.section("stage1b", config.stage1b);
  reader.get("stage2", config.stage2);
  reader.get("stage3", config.stage3);
  reader.finish();
}

WorldRunConfig parse_world_run_config(const std::string& text, const std::string& where, bool read_tokenizer) {
  const nlohmann::json json = parse_json(text, where);
  require(json.is_object(), "{}: expected a JSON object", where);
  require(!(json.contains("features") && json["features"].is_object() && json["features"].contains("queries")),
          "{}: features.queries comes from the world model config; set the counts there", where);
  WorldRunConfig c;
  ConfigReader reader(json, where);
  read_config(reader, c);
  c.vlm_config = vlm::load_vlm_config(c.vlm);
  if (read_tokenizer)
    c.vlm_config.llm.vocab_size =
        std::max<int64_t>(c.vlm_config.llm.vocab_size, sgdrive_tokenizer(c.tokenizer).vocab_size());
  c.world_config = world_model::load_world_model_config(c.world_model);
  c.features.queries = c.world_config.queries;
  require(c.tiling.tile_size == c.vlm_config.vision.image_size, "{}: tiling.tile_size {} is not the vision tower's {}",
          where, c.tiling.tile_size, c.vlm_config.vision.image_size);
  require(!c.vision_pretraining.enabled || c.tiling.max_tiles == 1,
          "{}: vision_pretraining needs one tile per image (tiling.max_tiles = 1), not {}", where, c.tiling.max_tiles);
  const world_model::OccupancyDecoderConfig& occ = c.world_config.occupancy;
  const OccupancyGridConfig& grid = c.features.occupancy;
  require(grid.nx() == occ.out_x && grid.ny() == occ.out_y && grid.nz() == occ.out_z,
          "{}: features.occupancy is a {}×{}×{} grid, the world model decodes {}×{}×{}", where, grid.nx(), grid.ny(),
          grid.nz(), occ.out_x, occ.out_y, occ.out_z);
  const world_model::AgentHeadConfig& agent = c.world_config.agent;
  require(!agent.future_selection || std::abs(agent.future_horizon_s - c.features.future_idx) < 1e-9,
          "{}: the world model's agent.future_horizon_s {} s is not the features' future frame, {} s ahead", where,
          agent.future_horizon_s, c.features.future_idx);  // one future_idx is 1 s (features/sample.h)
  // The later stages' sections, read as their runs will read them: a typo is found before stage 1.
  if (!c.stage2.is_null()) parse_planner_run_config(c.stage2.dump(), where + ": stage2");
  if (!c.stage3.is_null()) check_rft_config(c.stage3.dump(), where + ": stage3");
  return c;
}

namespace {

// The config section's frozen prefixes must name parameters of the module it trains.
void require_frozen_prefixes(const torch::nn::Module& module, const std::vector<std::string>& frozen,
                             const std::string& where, const char* section) {
  const std::string prefix = unmatched_frozen_prefix(module, frozen);
  require(prefix.empty(), "{}: {}: field 'frozen': prefix '{}' matches no parameter", where, section, prefix);
}

// Each stage's frozen prefixes must name parameters of the network: a typo in stage 1b's is an
// error before the first step, not after the vision pretraining and stage 1a.
void require_frozen_prefixes(const SGDrive& model, const WorldRunConfig& config, const std::string& where) {
  require_frozen_prefixes(*model, config.stage1a.frozen, where, "stage1a");
  require_frozen_prefixes(*model, config.stage1b.frozen, where, "stage1b");
}

}  // namespace

void check_world_run_config(const std::string& name_or_path) {
  std::string where;
  const std::string text = world_run_config_text(name_or_path, where);
  const WorldRunConfig config = parse_world_run_config(text, where);
  SGDrive model = make_sgdrive(config);
  require_frozen_prefixes(model, config, where);
  if (config.vision_pretraining.enabled)  // it trains a module of its own names
    require_frozen_prefixes(VisionPretrainer(model), config.vision_pretraining.train.frozen, where,
                            "vision_pretraining: train");
}

std::string world_run_config_text(const std::string& name_or_path, std::string& where) {
  const PresetJson preset = load_preset_json("sgdrive", name_or_path, "SGDrive run config");
  where = preset.where;
  return preset.json.dump(2) + "\n";
}

namespace {

// What `build` makes of each scene of `split` (max_samples of them, evenly spaced, when > 0), on
// `threads` threads with a progress line.
template <typename T, typename Build>
std::vector<T> per_scene(const Dataset& data, const std::string& split, int threads, int64_t max_samples,
                         const std::string& label, const Build& build) {
  std::vector<std::string> tokens = data.scene_tokens(split);
  require(!tokens.empty(), "{}: split '{}' has no scenes", data.path(), split);
  if (max_samples > 0) tokens = evenly_spaced(tokens, size_t(max_samples));
  std::vector<T> out(tokens.size());
  Progress progress(label + " " + split, tokens.size(), "scenes");
  parallel_for(tokens.size(), resolve_threads(threads), [&](size_t i) {
    out[i] = build(tokens[i]);
    progress.advance();
  });
  progress.finish();
  return out;
}

}  // namespace

std::vector<WorldSample> load_world_samples(const Dataset& data, const std::string& split,
                                            const FeatureConfig& features, int threads, int64_t max_samples) {
  return per_scene<WorldSample>(data, split, threads, max_samples, "samples", [&](const std::string& token) {
    return build_world_sample(load_world_sample_scene(data, token, features), features);
  });
}

std::vector<ImageObjectExample> load_image_object_examples(const Dataset& data, const std::string& split,
                                                           const WorldRunConfig& config, int threads,
                                                           int64_t max_samples) {
  const std::string& camera = config.features.camera;
  const int grid = config.vlm_config.vision.grid() / config.vlm_config.shuffle_factor();
  return per_scene<ImageObjectExample>(data, split, threads, max_samples, "images", [&](const std::string& token) {
    const Scene scene = data.scene(token, SensorRequest{{camera}, false, {Scene::kCurrentFrame}});
    return image_object_example(scene, camera, grid, config.vision_pretraining.max_range_m);
  });
}

SGDrive make_sgdrive(const WorldRunConfig& config, vlm::LoadReport* report) {
  torch::manual_seed(config.stage1b.seed);  // the world-query banks, encoder and heads (§4.2 init)
  SGDrive model(config.vlm_config, config.world_config);
  vlm::init_weights(*model->vlm, config.stage1b.seed);
  if (!config.init_weights.empty() && report) {
    vlm::LoadOptions options;
    options.ignore_unexpected = true;
    options.grow_vocabulary = true;
    *report = vlm::load_weights(*model->vlm, vlm::Checkpoint::open(config.init_weights), options);
    spdlog::info("{}: loaded {} VLM tensors{}{}", config.init_weights, report->loaded.size(),
                 report->grown.empty() ? "" : fmt::format("; {}", fmt::join(report->grown, "; ")),
                 report->unexpected.empty() ? "" : fmt::format("; ignored {}", fmt::join(report->unexpected, ", ")));
  }
  return model;
}

void write_init_report(const std::string& path, const std::string& source, const vlm::LoadReport& report,
                       const SGDrive& model) {
  std::vector<std::string> fresh;  // the parameters outside the VLM: world queries, encoder, heads
  for (const auto& item : model->named_parameters())
    if (item.key().rfind("vlm.", 0) != 0) fresh.push_back(item.key());
  const nlohmann::json j = {{"source", source},       {"loaded", report.loaded},
                            {"grown", report.grown},  {"ignored", report.unexpected},
                            {"new", fresh},           {"lm_head_from_embedding", report.lm_head_from_embedding}};
  write_file_atomic(path, j.dump(2) + "\n");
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

namespace {

constexpr const char* kThresholdsFile = "detection_thresholds.json";

nlohmann::json thresholds_json(const DetectionThresholds& t) {
  auto value = [](std::optional<double> v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); };
  return {{"agent", value(t.agent)}, {"agent_future", value(t.agent_future)}};
}

DetectionThresholds read_thresholds(const std::string& path) {
  if (!fs::exists(path)) return {};  // a run from before the calibration: the uncalibrated rule
  const nlohmann::json j = read_json_file(path);
  auto field = [&](const char* key) -> std::optional<double> {
    require(j.is_object() && j.contains(key), "{}: missing field '{}'", path, key);
    if (j[key].is_null()) return std::nullopt;
    require(j[key].is_number() && j[key].get<double>() > 0 && j[key].get<double>() <= 1,
            "{}: field '{}' must be null or a probability in (0, 1]", path, key);
    return j[key].get<double>();
  };
  return {field("agent"), field("agent_future")};
}

// The agent groups' operating points, from the trained model's predictions of at most 256 train
// samples spread evenly over the split (features/world_heads_eval.h).
DetectionThresholds calibrate_on_train(SGDrive& model, const std::vector<WorldSample>& samples,
                                       const world_model::BatchFormat& format, int batch_size) {
  const std::vector<WorldSample> subset = evenly_spaced(samples, 256);
  return calibrate_detection_thresholds(predict_world(*model, subset, format, batch_size), subset);
}

}  // namespace

WorldRun load_world_run(const std::string& run_dir) {
  const std::string config_path = (fs::path(run_dir) / "config.json").string();
  WorldRunConfig config = parse_world_run_config(read_file(config_path), config_path);
  WorldRun run{config, sgdrive_tokenizer(config.tokenizer), make_sgdrive(config),
               read_thresholds((fs::path(run_dir) / kThresholdsFile).string())};
  load_model_weights(latest_checkpoint((fs::path(run_dir) / "stage1b").string()), *run.model);
  run.model->eval();
  return run;
}

// The data set of the vision pretraining's images (VisionPretrainingConfig::world).
std::string vision_data_path(const VisionPretrainingConfig& config, const WorldTrainOptions& options) {
  if (!options.vision_data.empty()) return options.vision_data;
  if (config.world.empty()) return options.data;
  const std::string path = (fs::path(options.out) / "vision_world.sqlite").string();
  if (!fs::exists(path)) {
    spdlog::info("generating the '{}' world for the vision pretraining: {}", config.world, path);
    generate_dataset(load_world_preset(config.world), path, options.threads);
  }
  return path;
}

// The run config with its VLM, tokenizer and initial weights all taken from a Hugging Face model
// directory (config.json, tokenizer.json, safetensors), named by its absolute path.
std::string with_pretrained_model(const std::string& config_json, const std::string& model_dir) {
  require(fs::is_directory(model_dir), "--model {}: not a directory", model_dir);
  nlohmann::json j = nlohmann::json::parse(config_json);
  const std::string dir = fs::absolute(model_dir).lexically_normal().string();
  j["vlm"] = j["tokenizer"] = j["init_weights"] = dir;
  return j.dump(2) + "\n";
}

WorldTrainReport train_world(const WorldTrainOptions& options) {
  // In a distributed job every rank trains; rank 0 alone writes the run's files and, after stage
  // 1b, calibrates the detection thresholds and scores the test split.
  ProcessGroup& group = ProcessGroup::world();
  // The configuration: on resume the run's own (a different --config is an error), else --config.
  const std::string run_config_path = (fs::path(options.out) / "config.json").string();
  std::string where = run_config_path, config_json;
  const auto given_config = [&] {
    std::string text = world_run_config_text(options.config.empty() ? "tiny" : options.config, where);
    return options.model.empty() ? text : with_pretrained_model(text, options.model);
  };
  if (options.resume && fs::exists(run_config_path)) {
    config_json = read_file(run_config_path);
    if (!options.config.empty()) {  // the run's own, or one that differs only where a resume may
      const std::string given = given_config();
      require_resumable_config(config_json, given, fmt::format("{} (resumed with --config {})", options.out, where));
      config_json = given;
    }
  } else {
    require(!fs::exists(run_config_path), "{}: already holds a stage-1 run; pass --resume or choose another folder",
            options.out);
    config_json = given_config();
  }
  const WorldRunConfig config = parse_world_run_config(config_json, where);
  require(options.model.empty() || config.init_weights == fs::absolute(options.model).lexically_normal().string(),
          "{}: the run started from '{}', not --model '{}'", run_config_path, config.init_weights, options.model);
  use_one_intra_op_thread();
  vlm::LoadReport init;
  SGDrive model = make_sgdrive(config, &init);
  require_frozen_prefixes(model, config, where);  // all checked before the run writes anything
  group.barrier();  // every rank has looked for the run's config before rank 0 writes it
  if (group.main()) {
    fs::create_directories(options.out);
    if (!fs::exists(run_config_path) || read_file(run_config_path) != config_json)
      write_file_atomic(run_config_path, config_json);
  }

  WorldTrainReport report;
  const auto load_start = std::chrono::steady_clock::now();
  const Dataset dataset(options.data);
  const std::vector<WorldSample> samples =
      load_world_samples(dataset, options.split, config.features, options.threads, options.max_samples);
  report.samples = int64_t(samples.size());
  report.load_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - load_start).count();

  const std::vector<std::string> splits = dataset.splits();
  const bool evaluate = !options.eval_split.empty() &&
                        std::find(splits.begin(), splits.end(), options.eval_split) != splits.end();
  const Tokenizer tokenizer = sgdrive_tokenizer(config.tokenizer);
  if (!config.init_weights.empty()) {
    const std::string path = (fs::path(options.out) / "init_weights.json").string();
    if (group.main() && !fs::exists(path)) write_init_report(path, config.init_weights, init, model);
  }
  // Stage 1a, unless skipped; stage 1b starts from its final weights (or resumes its own run).
  const bool resume_1b = has_checkpoint((fs::path(options.out) / "stage1b").string());
  const bool resume_1a = has_checkpoint((fs::path(options.out) / "stage1a").string());
  if (config.vision_pretraining.enabled && !resume_1a && !resume_1b) {
    std::string vision_path;  // a world generated into the run: by rank 0, then read by every rank
    group.main_first([&] { vision_path = vision_data_path(config.vision_pretraining, options); });
    const Dataset vision_data(vision_path);
    const std::vector<ImageObjectExample> images =
        load_image_object_examples(vision_data, options.split, config, options.threads, options.max_samples);
    std::vector<ImageObjectExample> eval_images;
    if (evaluate) eval_images = load_image_object_examples(dataset, options.eval_split, config, options.threads,
                                                           options.max_samples);
    report.vision = pretrain_vision(config.vision_pretraining, model, images, config.tiling, options, config_json,
                                    evaluate ? &eval_images : nullptr, report.vision_evaluation);
    if (report.vision.steps < report.vision.total_steps) return report;  // stopped by stop_after
  }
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
  if (!report.complete || !group.main()) return report;
  model->eval();
  const DetectionThresholds thresholds = calibrate_on_train(model, samples, format, config.stage1b.batch_size);
  write_file_atomic((fs::path(options.out) / kThresholdsFile).string(), thresholds_json(thresholds).dump(2) + "\n");
  if (evaluate) {
    std::vector<Vec2> goals;
    for (const WorldSample& s : samples) goals.push_back(s.goal);
    report.evaluation =
        evaluate_world(*model, load_world_samples(dataset, options.eval_split, config.features, options.threads,
                                                  options.max_samples),
                       format, prior_prediction(samples, mean_goal(goals)), config.stage1b.batch_size, thresholds,
                       config.features.future_idx);
    write_file_atomic((fs::path(options.out) / ("eval-" + options.eval_split + ".json")).string(),
                      nlohmann::json(report.evaluation).dump(2) + "\n");
  }
  return report;
}

}  // namespace sgdrive
