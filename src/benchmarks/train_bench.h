// `sgdrive bench train`: the time and memory of one SGDrive stage-1b training step with
// random weights and a synthetic batch: forward (ViT, world-query encoder,
// prefill under the structured mask, heads and the §7 loss), backward, gradient clipping and the
// AdamW update, with the run config's freezing; with `shard_ranks` > 1, as rank 0 of a job that
// shards AdamW's moments over that many ranks (train/sharded_adamw.h) holds them. Torch-free header: the CLI calls it without libtorch.
//
// The LLM's decoder layers all have one shape, so time and memory grow linearly in their number:
// `llm_layers` runs a truncated stack (2 and 4, say) and the report's per-layer slope extends it to
// the full depth where the full model does not fit the machine.
#pragma once

#include <cstdint>
#include <string>

namespace sgdrive {

struct TrainBenchOptions {
  std::string config = "tiny";  // configs/sgdrive preset (tiny, sgdrive-2b) or a JSON file
  int threads = 0;              // intra-op threads; 0: one, as training runs (model/torch_threads.h)
  int steps = 2;                // training steps; the first warms up, the fastest of the rest is shown
  int batch_size = 0;           // 0: the config's stage1b.batch_size (one micro-batch)
  int tiles_per_frame = 0;      // 0: the config's tiling of a 1920×1080 NAVSIM frame (§2.1)
  int text_tokens = 460;        // prompt tokens that are neither image nor query rows (§2.5)
  int answer_tokens = 80;       // labelled assistant tokens (the trajectory text, §2.5)
  int llm_layers = 0;           // 0: the config's depth; N: the first N decoder layers only
  int shard_ranks = 1;           // > 1: rank 0 of a job this large with the optimiser state sharded
  uint64_t seed = 0;
  std::string out;              // JSON report, optional
};

// Prints the parameter counts, the parameter-state memory (weights, gradients, AdamW moments), the
// phase times of the fastest step and the peak RSS; returns the process exit status.
int run_train_bench(const TrainBenchOptions& options);

}  // namespace sgdrive
