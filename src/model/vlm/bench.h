// `sgdrive bench vlm`: throughput of the InternVL3 network with random weights (issue 3
// "Performance"). Torch-free header: the CLI calls it without including libtorch.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace sgdrive::vlm {

struct VlmBenchOptions {
  std::string config = "tiny";                  // preset name or JSON path
  std::string device = "cpu";                   // any torch device string: cpu, cuda, cuda:1
  std::string dtype = "float32";                // float32 | bfloat16 (the network; sgemm is float32)
  int threads = 0;                              // 0: libtorch's default
  int vit_tiles = 1;                            // tiles per ViT call
  std::vector<int> prefill_tokens = {1024, 5000};
  int repeats = 1;                              // best of this many timed runs
  uint64_t seed = 0;
  std::string out;                              // JSON report, optional
};

// Prints a table (sgemm GFLOP/s, ViT ms per tile, prefill tokens/s and its share of sgemm
// throughput, peak RSS); returns the process exit status.
int run_vlm_bench(const VlmBenchOptions& options);

}  // namespace sgdrive::vlm
