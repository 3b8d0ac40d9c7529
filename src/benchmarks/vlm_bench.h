// `sgdrive bench vlm`: throughput of the InternVL3 network with random weights.
// Torch-free header: the CLI calls it without including libtorch.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "model/vlm/vlm_config.h"

namespace sgdrive::vlm {

struct VlmBenchOptions {
  std::string config = "tiny";                  // preset name or JSON path
  std::string model;                            // a Hugging Face model directory: its sizes and weights
  std::string device = "cpu";                   // any torch device string: cpu, cuda, cuda:1
  std::string dtype = "float32";                // float32 | bfloat16 (the network; sgemm is float32)
  int threads = 0;                              // intra-op threads; 0: one (model/torch_threads.h)
  int vit_tiles = 1;                            // tiles per ViT call
  std::vector<int> prefill_tokens = {1024, 5000};
  int repeats = 1;                              // best of this many timed runs
  uint64_t seed = 0;
  std::string out;                              // JSON report, optional
};

// Prints a table (sgemm GFLOP/s, ViT ms per tile, prefill tokens/s and its share of sgemm
// throughput, peak RSS); returns the process exit status.
int run_vlm_bench(const VlmBenchOptions& options);

// What other benches share (`sgdrive bench plan`, `sgdrive bench train`).

// Wall time between successive laps.
class LapTimer {
 public:
  double lap() {
    const auto now = std::chrono::steady_clock::now();
    const double s = std::chrono::duration<double>(now - last_).count();
    last_ = now;
    return s;
  }

 private:
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

// The machine's float32 matmul rate on `device`: square 2048² products, for at least a second.
double sgemm_gflops(const std::string& device);
// Matmul FLOPs (2 per multiply-add) of the vision tower and projector for `tiles` tiles.
double vit_flops(const VlmConfig& config, int tiles);
// A prefill's shape as attention() and the decoder run it: `tokens` rows, of which the last layer
// keeps `kept` (Qwen2ModelImpl's rows), and the query-key pairs scored per head in each layer
// but the last (`pairs`) and in the last (`last_pairs`), from scored_pairs (attention.h).
struct PrefillShape {
  int64_t tokens = 0, kept = 0;
  double pairs = 0, last_pairs = 0;
};
// Matmul FLOPs of that prefill up to the final norm (no LM head, as SGDrive runs it).
double prefill_flops(const LlmConfig& config, const PrefillShape& shape);
double peak_rss_mb();

}  // namespace sgdrive::vlm
