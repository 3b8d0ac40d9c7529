#include "benchmarks/plan_bench.h"

#include <cstdlib>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/presets.h"
#include "model/planner/sgdrive_planner.h"
#include "benchmarks/synthetic_prompt.h"
#include "model/torch_threads.h"
#include "benchmarks/vlm_bench.h"
#include "model/vlm/image_preprocess.h"
#include "model/vlm/internvl.h"
#include "model/world_model/structured_mask.h"
#include "model/world_model/world_queries.h"

namespace sgdrive {
namespace {

using world_model::QueryGroup;

// The parts of an SGDrive run config (configs/sgdrive/<name>.json) that the inference path needs,
// read as train/stage1_run.cpp and train/planner_run.cpp read them; data, features and training
// fields are theirs to check.
struct InferenceConfig {
  vlm::VlmConfig vlm;
  world_model::WorldModelConfig world;
  planner::PlannerConfig planner;
  vlm::TilingConfig tiling;
  int frames = 4;  // features.num_frames (§2.1)
};

InferenceConfig load_inference_config(const std::string& name_or_path) {
  const PresetJson preset = load_preset_json("sgdrive", name_or_path, "SGDrive config");
  ConfigReader reader(preset.json, preset.where);
  std::string vlm_name = "tiny", world_name = "tiny", planner_name = "small";
  reader.get("vlm", vlm_name);
  reader.get("world_model", world_name);
  InferenceConfig c;
  c.vlm = vlm::load_vlm_config(vlm_name);
  c.world = world_model::load_world_model_config(world_name);
  reader.section("tiling", c.tiling);
  reader.child("features").get("num_frames", c.frames, 1, 16);
  ConfigReader stage2 = reader.child("stage2");
  stage2.get("planner_preset", planner_name);
  c.planner = planner::load_planner_config(planner_name);
  stage2.section("planner", c.planner);
  require(c.tiling.tile_size == c.vlm.vision.image_size, "{}: tiling.tile_size {} is not the vision tower's {}",
          preset.where, c.tiling.tile_size, c.vlm.vision.image_size);
  require(c.vlm.llm.hidden == c.world.hidden && c.planner.cond_dim == c.world.hidden,
          "{}: the LLM width {}, the world model's {} and the planner's cond_dim {} differ", preset.where,
          c.vlm.llm.hidden, c.world.hidden, c.planner.cond_dim);
  return c;
}

// Matmul FLOPs (2 per multiply-add) of the §4.2 encoder over S visual tokens: per bank of Q
// queries and per layer the MHA (q and out projections over Q, k and v over S, QKᵀ and PV), the
// d → d → d MLP and the d → d/2 → d bottleneck; then the bank's ego fusion Linear(2d → d).
double encoder_flops(const world_model::WorldModelConfig& c, int64_t S) {
  const double d = c.hidden;
  auto bank = [&](double Q) {
    const double layer = 2 * d * d * (2 * Q + 2 * S) + 2 * 2 * Q * S * d + 2 * 2 * Q * d * d + 2 * Q * d * d;
    return c.encoder.layers * layer + 2 * Q * 2 * d * d;
  };
  return bank(c.queries.world_tokens()) + (c.queries.dream_world ? bank(c.queries.dream_tokens()) : 0);
}

// Matmul FLOPs of the planner context (§10 step 5): E = Linear(cond_dim → W) over the condition
// tokens, then each cross-attention layer's k and v projections over its key tokens.
double context_flops(const planner::PlannerConfig& c, const QueryCounts& q) {
  auto tokens = [&](const std::vector<QueryGroup>& groups) {
    double n = 0;
    for (QueryGroup g : groups) n += world_model::group_tokens(q, g);
    return n;
  };
  double flops = 2 * tokens(c.condition_groups) * c.cond_dim * c.width;
  for (const auto& groups : c.cross_key_groups()) flops += 2 * 2 * tokens(groups) * c.width * c.width;
  return flops;
}

int64_t parameters(const torch::nn::Module& module) {
  int64_t n = 0;
  for (const torch::Tensor& p : module.parameters()) n += p.numel();
  return n;
}

double load_average() {
  double load[1] = {0};
  return getloadavg(load, 1) == 1 ? load[0] : -1;
}

struct Stage {
  std::string name;
  double seconds = 0;
  double flops = 0;          // 0: not counted
  bool detail = false;       // a sub-row: part of the row above, not added to the frame
  double weight_bytes = 0;   // bf16 weights the stage reads once (the roofline's memory side)
};

// NVIDIA's H100 SXM data sheet: 989 TFLOP/s dense bf16 tensor cores, 3.35 TB/s HBM3. A stage's
// roofline time is the larger of its FLOPs at that peak and its weights read at that bandwidth
// (activations ignored): a lower bound an implementation approaches, labelled as an estimate.
constexpr double kH100Flops = 989e12, kH100BytesPerSecond = 3.35e12;
double h100_roofline_seconds(const Stage& s) {
  return std::max(s.flops / kH100Flops, s.weight_bytes / kH100BytesPerSecond);
}

// One frame's inputs, built once: random tiles, the synthetic prompt, ego state and history.
struct FrameInputs {
  torch::Tensor pixels;      // [vit_tiles, 3, S, S]
  int64_t encoded_tiles = 0; // tiles the ViT encodes this frame: all, or the newest frame's (streaming)
  torch::Tensor input_ids;   // [1, L]
  torch::Tensor key_valid;   // [1, L], all true (batch 1 needs no padding, §10 step 2)
  std::vector<world_model::QueryLayout> layouts;
  torch::Tensor positions;   // query_positions(layouts)
  torch::Tensor ego, history, status;  // [1, 11], [1, 12], [1, 8]
  int64_t tiles = 0;         // the frame's tiles; pixels holds the first vit_tiles of them
};

struct Models {
  vlm::InternVL vlm{nullptr};
  world_model::WorldQueryEncoder encoder{nullptr};
  planner::SGDrivePlanner planner{nullptr};
};

// §10 steps 1–5, each stage timed (the occupancy / agent / goal heads do not run at inference).
// With fewer ViT tiles than the frame holds, their embeddings are repeated to fill the image rows
// and the ViT time is scaled by tiles / vit_tiles (the tiles are independent).
std::vector<Stage> run_frame(Models& m, const InferenceConfig& c, const FrameInputs& in, uint64_t seed) {
  const int64_t vit_tiles = in.pixels.size(0), d = c.world.hidden;
  const QueryCounts& counts = c.world.queries;
  std::vector<Stage> stages;
  vlm::LapTimer timer;
  torch::Tensor images = m.vlm->encode_images(in.pixels);
  const double vit_weights = 2.0 * double(parameters(*m.vlm->vision_model) + parameters(*m.vlm->mlp1));
  stages.push_back({fmt::format("ViT + projector ({} tiles)", in.encoded_tiles),
                    timer.lap() * double(in.encoded_tiles) / double(vit_tiles),
                    vlm::vit_flops(c.vlm, int(in.encoded_tiles)), false, vit_weights});
  if (vit_tiles < in.tiles) images = images.repeat({(in.tiles + vit_tiles - 1) / vit_tiles, 1, 1}).narrow(0, 0, in.tiles);
  torch::Tensor embeddings = m.vlm->embed(in.input_ids, images, PromptIds(c.vlm.llm.vocab_size).image_context);
  stages.push_back({"token embedding", timer.lap()});
  const world_model::EncodedQueries q = m.encoder->forward(images.reshape({1, -1, d}), in.ego, in.history);
  embeddings = world_model::replace_query_embeddings(embeddings, in.positions,
                                                     q.dream.defined() ? torch::cat({q.world, q.dream}, 1) : q.world);
  stages.push_back({"world-query encoder", timer.lap(), encoder_flops(c.world, images.size(0) * images.size(1)), false,
                    2.0 * double(parameters(*m.encoder))});
  const torch::Tensor mask = world_model::attention_bias(in.layouts, in.key_valid, c.world.mask);
  stages.push_back({"attention mask", timer.lap()});
  // As the agent runs it (SGDriveRows::queries): the last layer on the query rows alone.
  const torch::Tensor query_rows = m.vlm->prefill(embeddings, mask, {}, nullptr, in.positions);
  const size_t prefill_stage = stages.size();
  stages.push_back({"LLM prefill", timer.lap(), 0, false, 2.0 * double(parameters(*m.vlm->language_model))});
  const planner::PlannerInputs inputs{world_model::split_query_states(query_rows, counts), in.status, in.history};
  stages.push_back({"query extraction", timer.lap()});
  const planner::PlannerContext context = m.planner->context(inputs);
  stages.push_back({"planner context (E, cross K/V)", timer.lap(), context_flops(c.planner, counts), false,
                    2.0 * double(parameters(*m.planner))});
  planner::SamplerOptions options;
  options.eta = c.planner.eta;
  const planner::DdimChain chain = m.planner->sample_chain(context, options, at::detail::createCPUGenerator(seed));
  stages.push_back({fmt::format("DDIM sampler ({} steps)", chain.timesteps.size()), timer.lap()});
  // The same denoising calls again, one by one: what each step costs with the context reused.
  for (size_t i = 0; i < chain.timesteps.size(); ++i) {
    m.planner->forward(chain.states[i], torch::full({1}, chain.timesteps[i], torch::kLong), context);
    stages.push_back({fmt::format("  DiT step t={}", chain.timesteps[i]), timer.lap(), 0, true});
  }
  // Counted after the frame: scanning the mask for the scored pairs is not part of it.
  stages[prefill_stage].flops = vlm::prefill_flops(
      c.vlm.llm, {in.input_ids.size(1), in.positions.size(1), vlm::scored_pairs(mask, c.vlm.llm.heads),
                  vlm::scored_pairs(mask.index_select(2, in.positions[0]), c.vlm.llm.heads)});
  return stages;
}

double frame_seconds(const std::vector<Stage>& stages) {
  double total = 0;
  for (const Stage& s : stages)
    if (!s.detail) total += s.seconds;
  return total;
}

FrameInputs make_inputs(const InferenceConfig& c, const PlanBenchOptions& o) {
  FrameInputs in;
  const int tiles_per_frame = o.tiles_per_frame > 0
                                  ? o.tiles_per_frame
                                  : vlm::tile_count(vlm::choose_tile_grid(1920, 1080, c.tiling), c.tiling);
  in.tiles = int64_t(c.frames) * tiles_per_frame;
  require(o.vit_tiles >= 0 && o.vit_tiles <= in.tiles, "--vit-tiles {}: must lie in [0, {}] (0 = all the tiles)",
          o.vit_tiles, in.tiles);
  in.encoded_tiles = o.streaming ? tiles_per_frame : in.tiles;
  const int64_t vit_tiles = std::min<int64_t>(o.vit_tiles > 0 ? o.vit_tiles : in.tiles, in.encoded_tiles);
  const int64_t S = c.vlm.vision.image_size;
  const PromptIds special(c.vlm.llm.vocab_size);
  const std::vector<int64_t> ids = synthetic_prompt(c.frames, int64_t(tiles_per_frame) * c.vlm.tokens_per_tile(),
                                                    c.world.queries, o.text_tokens, special, o.seed);
  require(int64_t(ids.size()) <= c.vlm.llm.max_positions, "the prompt's {} tokens exceed llm.max_positions {} of '{}'",
          ids.size(), c.vlm.llm.max_positions, c.vlm.name);
  torch::manual_seed(o.seed);
  in.pixels = torch::randn({vit_tiles, 3, S, S});
  in.input_ids = torch::tensor(ids, torch::kInt64).unsqueeze(0);
  in.key_valid = torch::ones_like(in.input_ids, torch::kBool);
  in.layouts = {world_model::find_query_layout(ids, special.world, special.dream, c.world.queries)};
  in.positions = world_model::query_positions(in.layouts);
  in.ego = torch::randn({1, c.world.encoder.ego_dim});
  in.history = torch::randn({1, c.world.encoder.history_dim});
  in.status = torch::randn({1, c.planner.status_dim});
  return in;
}

Models make_models(const InferenceConfig& c, uint64_t seed) {
  torch::manual_seed(seed);
  Models m{vlm::InternVL(c.vlm), world_model::WorldQueryEncoder(c.world), planner::SGDrivePlanner(c.planner)};
  vlm::init_weights(*m.vlm, seed);
  m.vlm->eval();
  m.encoder->eval();
  m.planner->eval();
  return m;
}

void print_table(const std::vector<Stage>& stages, double sgemm_gflops, nlohmann::json& report) {
  const double total = frame_seconds(stages);
  fmt::print("{:<34} {:>10} {:>8} {:>9} {:>14} {:>10} {:>15}\n", "stage", "ms", "% frame", "GFLOP", "sgemm-bound ms",
             "% of sgemm", "H100 est. ms");
  report["stages"] = nlohmann::json::array();
  double h100_total = 0;
  for (const Stage& s : stages) {
    const double ms = 1e3 * s.seconds, bound_ms = 1e3 * s.flops / (sgemm_gflops * 1e9);
    const double h100_ms = 1e3 * h100_roofline_seconds(s);
    if (!s.detail) h100_total += h100_ms;
    if (s.flops > 0)
      fmt::print("{:<34} {:>10.2f} {:>7.1f}% {:>9.2f} {:>14.2f} {:>9.1f}% {:>15.3f}\n", s.name, ms,
                 100 * s.seconds / total, s.flops / 1e9, bound_ms, 100 * bound_ms / ms, h100_ms);
    else
      fmt::print("{:<34} {:>10.2f} {:>7.1f}% {:>9} {:>14} {:>10} {:>15}\n", s.name, ms, 100 * s.seconds / total, "", "",
                 "", "");
    report["stages"].push_back({{"name", s.name}, {"ms", ms}, {"percent", 100 * s.seconds / total},
                                {"gflop", s.flops / 1e9}, {"detail", s.detail}, {"h100_estimate_ms", h100_ms}});
  }
  fmt::print("{:<34} {:>10.2f} {:>7.1f}% {:>48.3f}\n", "frame", 1e3 * total, 100.0, h100_total);
  fmt::print("H100 est.: roofline of the counted stages at 989 TFLOP/s bf16 and 3.35 TB/s (data-sheet peaks), "
             "an estimate, not a measurement\n");
  report["frame_ms"] = 1e3 * total;
  report["h100_estimate_ms"] = h100_total;
}

}  // namespace

int run_plan_bench(const PlanBenchOptions& o) {
  require(o.repeats >= 1, "--repeats must be at least 1");
  require(o.tiles_per_frame >= 0, "--tiles-per-frame must be at least 0 (0 = the config's tiling)");
  const InferenceConfig c = load_inference_config(o.config);
  if (o.threads > 0) torch::set_num_threads(o.threads);
  else use_one_intra_op_thread();
  torch::NoGradGuard no_grad;
  const FrameInputs in = make_inputs(c, o);
  const int64_t tokens = in.input_ids.size(1), image = in.tiles * c.vlm.tokens_per_tile();
  const int64_t queries = in.positions.size(1);
  Models m = make_models(c, o.seed);
  const double load_before = load_average();
  fmt::print("SGDrive '{}': VLM {} ({:.3f} B), world-query encoder {} ({:.1f} M), planner {} ({:.1f} M), float32, "
             "cpu, {} thread(s)\n",
             o.config, c.vlm.name, parameters(*m.vlm) / 1e9, c.world.name, parameters(*m.encoder) / 1e6,
             c.planner.name, parameters(*m.planner) / 1e6, torch::get_num_threads());
  fmt::print("tokens {} = {} image ({} frames × {} tiles × {}) + {} query + {} text; ViT encodes {} tile(s){}, run "
             "on {}\n",
             tokens, image, c.frames, in.tiles / c.frames, c.vlm.tokens_per_tile(), queries, tokens - image - queries,
             in.encoded_tiles, o.streaming ? " (streaming: the newest frame's)" : "", in.pixels.size(0));
  const double sgemm = vlm::sgemm_gflops("cpu");
  fmt::print("sgemm fp32 2048²: {:.1f} GFLOP/s; load average {:.2f}\n", sgemm, load_before);

  if (o.warmup) run_frame(m, c, in, o.seed);
  std::vector<Stage> best;
  for (int r = 0; r < o.repeats; ++r) {
    std::vector<Stage> stages = run_frame(m, c, in, o.seed);
    if (best.empty() || frame_seconds(stages) < frame_seconds(best)) best = std::move(stages);
  }
  nlohmann::json report = {{"config", o.config}, {"threads", torch::get_num_threads()}, {"tokens", tokens},
                           {"image_tokens", image}, {"query_tokens", queries}, {"tiles", in.tiles},
                           {"vit_tiles", in.pixels.size(0)}, {"encoded_tiles", in.encoded_tiles},
                           {"streaming", o.streaming}, {"repeats", o.repeats}, {"warmup", o.warmup},
                           {"sgemm_gflops", sgemm}};
  print_table(best, sgemm, report);
  report["peak_rss_mb"] = vlm::peak_rss_mb();
  report["load_average"] = {load_before, load_average()};
  fmt::print("peak RSS {:.0f} MB; load average {:.2f} before, {:.2f} after\n", vlm::peak_rss_mb(), load_before,
             load_average());
  if (!o.out.empty()) write_file_atomic(o.out, report.dump(2) + "\n");
  return 0;
}

}  // namespace sgdrive
