// `sgdrive bench plan`: the latency of one SGDrive inference frame (docs/reference/sgdrive.md §10) with random
// weights, stage by stage: ViT + projector, token embedding, world-query encoder, attention mask,
// LLM prefill, query extraction, planner context (E and the cross-attention K/V, once per frame)
// and the DDIM steps. Torch-free header: the CLI calls it without including libtorch.
#pragma once

#include <cstdint>
#include <string>

namespace sgdrive {

struct PlanBenchOptions {
  std::string config = "tiny";  // configs/sgdrive preset (tiny, sgdrive-2b) or a JSON file
  int threads = 0;              // intra-op threads; 0: one, as the agent runs (model/torch_threads.h)
  int repeats = 1;              // timed frames after the warm-up; the fastest frame is shown
  bool warmup = true;           // one untimed frame first (thread pool, allocator, caches)
  int tiles_per_frame = 0;      // 0: the config's tiling of a 1920×1080 NAVSIM frame (§2.1)
  int vit_tiles = 0;            // tiles run through the ViT (0: all); its time is scaled to all tiles
  int text_tokens = 460;        // tokens that are neither image nor query rows (§2.5: ≈ 450 + 10)
  // Streaming: only the newest camera frame's tiles go through the ViT; the older frames' image
  // embeddings are the ones computed when they were the newest (a log is driven frame by frame).
  bool streaming = false;
  uint64_t seed = 0;
  std::string out;              // JSON report, optional
};

// Prints the stage table (ms, % of the frame, GFLOP, the sgemm-bound time, and a roofline estimate
// of the stage on one H100: an estimate from published peaks, not a measurement) with the token
// count and peak RSS; returns the process exit status.
int run_plan_bench(const PlanBenchOptions& options);

}  // namespace sgdrive
