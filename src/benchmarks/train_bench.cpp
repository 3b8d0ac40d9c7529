#include "benchmarks/train_bench.h"

#include <algorithm>

#include "common/atomic_file.h"
#include "common/error.h"
#include "benchmarks/synthetic_prompt.h"
#include "model/torch_threads.h"
#include "benchmarks/vlm_bench.h"
#include "model/vlm/image_preprocess.h"
#include "model/world_model/structured_mask.h"
#include "model/world_model/world_queries.h"
#include "train/trainer.h"
#include "train/stage1_run.h"

namespace sgdrive {
namespace {

using world_model::WorldBatch;

// Safety-critical agents per synthetic sample (§6.2: a handful inside the camera wedge).
constexpr int kBenchAgents = 4;

// `batch_size` copies of one synthetic sample: the prompt of synthetic_prompt with `answer_tokens`
// labelled answer tokens after it, random tiles, ego and history, and random targets of the heads'
// shapes (occupancy ~5 % occupied, kBenchAgents boxes at t and t+n, a goal).
WorldBatch synthetic_batch(const WorldRunConfig& c, const TrainBenchOptions& o, int batch_size,
                           int64_t tiles_per_frame) {
  const vlm::VlmConfig& v = c.vlm_config;
  const world_model::WorldModelConfig& w = c.world_config;
  const int frames = c.features.num_frames;
  const PromptIds special(v.llm.vocab_size);
  std::vector<int64_t> ids = synthetic_prompt(frames, tiles_per_frame * v.tokens_per_tile(), w.queries,
                                              o.text_tokens, special, o.seed);
  const int64_t prompt = int64_t(ids.size());
  torch::manual_seed(o.seed);
  const torch::Tensor answer = torch::randint(0, special.text_end, {o.answer_tokens}, torch::kLong);
  for (int64_t i = 0; i < o.answer_tokens; ++i) ids.push_back(answer[i].item<int64_t>());
  require(int64_t(ids.size()) <= v.llm.max_positions, "the batch's {} tokens exceed llm.max_positions {} of '{}'",
          ids.size(), v.llm.max_positions, v.name);
  std::vector<int64_t> labels(ids.size(), world_model::kIgnoreLabel);
  for (size_t i = size_t(prompt) - 1; i + 1 < ids.size(); ++i) labels[i] = ids[i + 1];  // as tokenize_chat

  const int64_t B = batch_size, S = v.vision.image_size;
  WorldBatch b;
  b.input_ids = torch::tensor(ids, torch::kLong).unsqueeze(0).repeat({B, 1});
  b.labels = torch::tensor(labels, torch::kLong).unsqueeze(0).repeat({B, 1});
  b.key_valid = torch::ones_like(b.input_ids, torch::kBool);
  b.pixel_values = torch::randn({B * frames * tiles_per_frame, 3, S, S});
  b.ego = torch::randn({B, w.encoder.ego_dim});
  b.history = torch::randn({B, w.encoder.history_dim});
  b.layouts.assign(size_t(B), world_model::find_query_layout(ids, special.world, special.dream, w.queries));
  b.tokens = {special.image_context, special.world, special.dream, 0};
  b.queries = w.queries;
  const auto& occ = w.occupancy;
  auto grid = [&] { return (torch::rand({B, occ.out_x, occ.out_y, occ.out_z}) < 0.05).to(torch::kLong); };
  auto agents = [&] {
    std::vector<world_model::AgentTruth> truths;
    for (int64_t i = 0; i < B; ++i)
      truths.push_back({torch::randint(0, 3, {kBenchAgents}, torch::kLong), torch::rand({kBenchAgents, 7}) * 10});
    return truths;
  };
  if (w.queries.occ > 0) b.targets.occ = grid();
  if (w.queries.agent > 0) b.targets.agent = agents();
  if (w.queries.dream_world) {
    if (w.queries.occ > 0) b.targets.occ_future = grid();
    if (w.queries.agent > 0) b.targets.agent_future = agents();
  }
  if (w.queries.goal > 0) b.targets.goal = torch::randn({B, 2}) * 10;
  return b;
}

int64_t count(const std::vector<torch::Tensor>& tensors) {
  int64_t n = 0;
  for (const torch::Tensor& t : tensors) n += t.numel();
  return n;
}

struct StepTimes {
  double forward = 0, backward = 0, update = 0, loss = 0;
  double total() const { return forward + backward + update; }
};

}  // namespace

int run_train_bench(const TrainBenchOptions& o) {
  require(o.steps >= 1, "--steps must be at least 1");
  require(o.shard_ranks >= 1, "--shard-ranks must be at least 1");
  require(o.tiles_per_frame >= 0 && o.batch_size >= 0 && o.llm_layers >= 0 && o.answer_tokens >= 1,
          "--tiles-per-frame, --batch-size and --llm-layers must be ≥ 0 and --answer-tokens ≥ 1");
  std::string where;
  WorldRunConfig c = parse_world_run_config(world_run_config_text(o.config, where), where, /*read_tokenizer=*/false);
  const int full_layers = c.vlm_config.llm.layers;
  require(o.llm_layers <= full_layers, "--llm-layers {}: '{}' has {} decoder layers", o.llm_layers, c.vlm, full_layers);
  if (o.llm_layers > 0) c.vlm_config.llm.layers = o.llm_layers;
  c.init_weights.clear();  // random weights: nothing is read from disk
  if (o.threads > 0) torch::set_num_threads(o.threads);
  else use_one_intra_op_thread();
  const TrainConfig& train = c.stage1b;
  const int batch_size = o.batch_size > 0 ? o.batch_size : train.batch_size;
  const int64_t tiles_per_frame =
      o.tiles_per_frame > 0 ? o.tiles_per_frame : vlm::tile_count(vlm::choose_tile_grid(1920, 1080, c.tiling), c.tiling);

  world_model::SGDrive model = make_sgdrive(c);
  model->train();
  const std::vector<torch::Tensor> trainable = apply_freezing(*model, train.frozen);
  ShardedAdamW optimizer(train, *model, trainable, {0, o.shard_ranks});
  const WorldBatch batch = synthetic_batch(c, o, batch_size, tiles_per_frame);
  const int64_t total_parameters = count(model->parameters()), trainable_parameters = count(trainable);
  // fp32 weights, a gradient per trainable weight and AdamW's two moments (exp_avg, exp_avg_sq)
  // for the trainable weights of this rank's share.
  const double weights_gb = 4e-9 * total_parameters, gradients_gb = 4e-9 * trainable_parameters,
               moments_gb = 8e-9 * optimizer.share_elements();
  fmt::print("SGDrive '{}' stage 1b, random weights, float32, cpu, {} thread(s); LLM {} of {} decoder layers\n",
             o.config, torch::get_num_threads(), c.vlm_config.llm.layers, full_layers);
  fmt::print("batch {} × {} tokens ({} frames × {} tiles × {} image tokens, {} query, {} labelled answer)\n",
             batch_size, batch.input_ids.size(1), c.features.num_frames, tiles_per_frame, c.vlm_config.tokens_per_tile(),
             c.world_config.queries.world_tokens() + c.world_config.queries.dream_tokens(), o.answer_tokens);
  fmt::print("parameters {:.3f} B, trainable {:.3f} B (frozen: {}); weights {:.2f} GB + gradients {:.2f} GB + AdamW "
             "moments {:.2f} GB{} = {:.2f} GB\n",
             total_parameters / 1e9, trainable_parameters / 1e9, fmt::join(train.frozen, ", "), weights_gb,
             gradients_gb, moments_gb,
             o.shard_ranks > 1 ? fmt::format(" (rank 0's share of {} ranks)", o.shard_ranks) : std::string(),
             weights_gb + gradients_gb + moments_gb);

  torch::Generator generator = at::detail::createCPUGenerator(o.seed);
  std::vector<StepTimes> steps;
  for (int step = 0; step < o.steps; ++step) {
    StepTimes t;
    vlm::LapTimer timer;
    optimizer.zero_grad();
    const world_model::Stage1Loss loss =
        world_model::stage1_loss(*model, batch, model->forward(batch), generator, /*world=*/true);
    t.forward = timer.lap();
    loss.total.backward();
    t.backward = timer.lap();
    clip_gradients(trainable, train.grad_clip_norm);
    optimizer.step();
    t.update = timer.lap();
    t.loss = loss.total.item<double>();
    require(std::isfinite(t.loss), "bench train: the loss of step {} is not finite", step + 1);
    fmt::print("step {}: forward {:.2f} s, backward {:.2f} s, clip + AdamW {:.2f} s, total {:.2f} s (loss {:.3f})\n",
               step + 1, t.forward, t.backward, t.update, t.total(), t.loss);
    steps.push_back(t);
  }
  // The first step allocates the gradients and AdamW's moments; with more steps it is left out.
  const auto timed_begin = steps.size() > 1 ? steps.begin() + 1 : steps.begin();
  const StepTimes best = *std::min_element(timed_begin, steps.end(),
                                           [](const StepTimes& a, const StepTimes& b) { return a.total() < b.total(); });
  const double rss_gb = vlm::peak_rss_mb() / 1024;
  fmt::print("step {:.2f} s (forward {:.2f}, backward {:.2f}, update {:.2f}); peak RSS {:.2f} GB\n", best.total(),
             best.forward, best.backward, best.update, rss_gb);
  if (!o.out.empty()) {
    const nlohmann::json report = {
        {"config", o.config}, {"threads", torch::get_num_threads()}, {"llm_layers", c.vlm_config.llm.layers},
        {"llm_layers_full", full_layers}, {"batch_size", batch_size}, {"tokens", batch.input_ids.size(1)},
        {"tiles_per_frame", tiles_per_frame}, {"parameters", total_parameters},
        {"trainable_parameters", trainable_parameters}, {"shard_ranks", o.shard_ranks},
        {"moment_elements", optimizer.share_elements()}, {"parameter_state_gb", weights_gb + gradients_gb + moments_gb},
        {"step_s", best.total()}, {"forward_s", best.forward}, {"backward_s", best.backward},
        {"update_s", best.update}, {"steps", o.steps}, {"peak_rss_gb", rss_gb}};
    write_file_atomic(o.out, report.dump(2) + "\n");
  }
  return 0;
}

}  // namespace sgdrive
