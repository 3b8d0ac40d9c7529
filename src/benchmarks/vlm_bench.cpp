#include "benchmarks/vlm_bench.h"

#include <sys/resource.h>

#include <chrono>
#include <filesystem>
#include <functional>

#include "common/atomic_file.h"
#include "common/error.h"
#include "model/torch_threads.h"
#include "model/vlm/internvl.h"
#include "model/vlm/weights.h"

namespace sgdrive::vlm {

namespace {

void synchronize(const torch::Device& device) {
  if (device.is_cuda()) torch::cuda::synchronize(device.index());
}

// Best wall time of `repeats` runs of `work`, in seconds.
double best_seconds(int repeats, const torch::Device& device, const std::function<void()>& work) {
  double best = 1e300;
  for (int i = 0; i < repeats; ++i) {
    synchronize(device);
    auto start = std::chrono::steady_clock::now();
    work();
    synchronize(device);
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  return best;
}


}  // namespace

double sgemm_gflops(const std::string& device_name) {
  const torch::Device device(device_name);
  const int64_t n = 2048;
  torch::Tensor a = torch::randn({n, n}, torch::TensorOptions().device(device));
  torch::Tensor b = torch::randn({n, n}, torch::TensorOptions().device(device));
  torch::mm(a, b);  // warm-up: thread pool, caches
  int reps = 0;
  double elapsed = 0;
  while (elapsed < 1.0 || reps < 3) {
    elapsed += best_seconds(1, device, [&] { torch::mm(a, b); });
    ++reps;
  }
  return 2.0 * n * n * n * reps / elapsed / 1e9;
}

double vit_flops(const VlmConfig& c, int tiles) {
  const VisionConfig& v = c.vision;
  const double T = double(v.grid()) * v.grid() + 1, W = v.width;
  const double patch = 2 * (T - 1) * 3 * v.patch_size * v.patch_size * W;
  const double layer = 2 * T * (3 * W * W + W * W + 2 * W * v.mlp) + 2 * 2 * T * T * W;  // + QKᵀ and PV
  const double projector = 2.0 * c.tokens_per_tile() * (double(c.shuffled_width()) * c.llm.hidden +
                                                        double(c.llm.hidden) * c.llm.hidden);
  return tiles * (patch + v.layers * layer + projector);
}

double prefill_flops(const LlmConfig& c, const PrefillShape& shape) {
  const double h = c.hidden, q = double(c.heads) * c.head_dim, kv = double(c.kv_heads) * c.head_dim;
  const double L = double(shape.tokens);
  // One layer whose queries, attention output and MLP run on `rows` rows: K/V projections over all
  // L, then QKᵀ and PV over the scored pairs.
  auto layer = [&](double rows, double pairs) {
    return 2.0 * L * h * 2 * kv + 2.0 * rows * h * (2 * q + 3 * c.intermediate) + 2.0 * 2 * pairs * q;
  };
  return (c.layers - 1) * layer(L, shape.pairs) + layer(double(shape.kept), shape.last_pairs);
}

double peak_rss_mb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;  // Linux reports KiB
}

int run_vlm_bench(const VlmBenchOptions& o) {
  require(o.model.empty() || std::filesystem::is_directory(o.model), "--model {}: no such model directory", o.model);
  VlmConfig config = load_vlm_config(o.model.empty() ? o.config : o.model);
  require(o.vit_tiles >= 1 && o.repeats >= 1, "--tiles and --repeats must be at least 1");
  for (int L : o.prefill_tokens)
    require(L >= 1 && L <= config.llm.max_positions, "--tokens {}: must lie in [1, {}] (llm.max_positions of '{}')",
            L, config.llm.max_positions, config.name);
  const torch::ScalarType dtype = parse_dtype(o.dtype);
  torch::Device device(o.device);
  if (o.threads > 0) torch::set_num_threads(o.threads);
  else use_one_intra_op_thread();  // OpenBLAS still runs each matmul on every core
  torch::NoGradGuard no_grad;
  nlohmann::json report = {{"config", config.name}, {"device", device.str()}, {"dtype", o.dtype},
                           {"threads", torch::get_num_threads()}, {"parameters", parameter_count(config)}};
  fmt::print("model {}  ({:.3f} B parameters, {}, {} on {} thread(s))\n", config.name,
             parameter_count(config) / 1e9, o.dtype, device.str(), torch::get_num_threads());

  const double sgemm = sgemm_gflops(device.str());
  report["sgemm_gflops"] = sgemm;
  fmt::print("{:<28} {:>10.1f} GFLOP/s\n", "sgemm fp32 2048²", sgemm);

  InternVL model(config);
  init_weights(*model, o.seed);
  if (!o.model.empty()) {  // the checkpoint's own weights, every tensor accounted for
    const LoadReport loaded = load_weights(*model, Checkpoint::open(o.model));
    report["weights"] = {{"model", o.model}, {"tensors", loaded.loaded.size()},
                         {"lm_head_from_embedding", loaded.lm_head_from_embedding}};
    fmt::print("weights: {} tensors from {}{}\n", loaded.loaded.size(), o.model,
               loaded.lm_head_from_embedding ? " (lm_head from the embedding)" : "");
  }
  model->to(device, dtype);
  model->eval();

  const int S = config.vision.image_size;
  torch::Tensor pixels = torch::randn({o.vit_tiles, 3, S, S}, torch::TensorOptions().device(device));
  const double vit_s = best_seconds(o.repeats, device, [&] { model->encode_images(pixels); });
  const double vit_gflops = vit_flops(config, o.vit_tiles) / vit_s / 1e9;
  report["vit"] = {{"tiles", o.vit_tiles}, {"ms_per_tile", 1e3 * vit_s / o.vit_tiles}, {"gflops", vit_gflops},
                   {"sgemm_fraction", vit_gflops / sgemm}};
  fmt::print("{:<28} {:>10.1f} ms/tile  {:>7.1f} GFLOP/s  {:>5.1f}% of sgemm\n",
             fmt::format("ViT + mlp1 ({} tile(s))", o.vit_tiles), 1e3 * vit_s / o.vit_tiles, vit_gflops,
             100 * vit_gflops / sgemm);

  report["prefill"] = nlohmann::json::array();
  for (int L : o.prefill_tokens) {
    torch::Tensor x = torch::randn({1, L, config.llm.hidden}, torch::TensorOptions().device(device).dtype(dtype));
    const double seconds = best_seconds(o.repeats, device, [&] { model->prefill(x); });
    const double pairs = scored_pairs(causal_mask(L, 0, torch::kFloat), config.llm.heads);
    const double gflops = prefill_flops(config.llm, {L, L, pairs, pairs}) / seconds / 1e9;
    report["prefill"].push_back({{"tokens", L}, {"seconds", seconds}, {"tokens_per_s", L / seconds},
                                 {"gflops", gflops}, {"sgemm_fraction", gflops / sgemm}});
    fmt::print("{:<28} {:>10.1f} tok/s    {:>7.1f} GFLOP/s  {:>5.1f}% of sgemm  ({:.2f} s)\n",
               fmt::format("LLM prefill {} tokens", L), L / seconds, gflops, 100 * gflops / sgemm, seconds);
  }
  report["peak_rss_mb"] = peak_rss_mb();
  fmt::print("{:<28} {:>10.0f} MB\n", "peak RSS", peak_rss_mb());
  if (!o.out.empty()) write_file_atomic(o.out, report.dump(2) + "\n");
  return 0;
}

}  // namespace sgdrive::vlm
