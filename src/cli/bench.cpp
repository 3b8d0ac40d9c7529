// sgdrive bench: throughput and latency figures (DESIGN.md). `bench vlm`: the InternVL3 network
// with random weights; `bench plan`: one SGDrive inference frame, stage by stage (docs/reference/sgdrive.md §10);
// `bench train`: one stage-1b training step, its time and memory.
#include <memory>

#include "cli/commands.h"
#include "benchmarks/plan_bench.h"
#include "benchmarks/vlm_bench.h"
#include "benchmarks/train_bench.h"

namespace sgdrive::cli {

void add_bench(CLI::App& app) {
  CLI::App* bench = app.add_subcommand("bench", "Throughput and latency figures");
  bench->require_subcommand(1);

  auto vlm = std::make_shared<vlm::VlmBenchOptions>();
  CLI::App* cmd = bench->add_subcommand("vlm", "InternVL3 with random weights (or --model's): sgemm GFLOP/s, ViT ms per tile, "
                                               "LLM prefill tokens/s and its share of sgemm, peak RSS");
  CLI::Option* config = cmd->add_option("--config", vlm->config,
                                         "Model config: internvl3-2b, tiny, a JSON file, or a Hugging Face model "
                                         "directory (its config.json: the sizes; the weights stay random)")
                            ->capture_default_str();
  cmd->add_option("--model", vlm->model,
                  "A Hugging Face model directory (config.json and model.safetensors or its shards): the sizes and "
                  "the weights, every tensor checked")
      ->excludes(config);
  cmd->add_option("--threads", vlm->threads, "Intra-op threads (0 = one, as training and the agents run; OpenBLAS uses every core)");
  cmd->add_option("--device", vlm->device, "Torch device (cpu, cuda, ...)")->capture_default_str();
  cmd->add_option("--dtype", vlm->dtype, "float32 or bfloat16")->capture_default_str();
  cmd->add_option("--tiles", vlm->vit_tiles, "Tiles per ViT call")->capture_default_str();
  cmd->add_option("--tokens", vlm->prefill_tokens, "Prefill lengths")->capture_default_str();
  cmd->add_option("--repeats", vlm->repeats, "Timed runs per figure (the best is kept)")->capture_default_str();
  cmd->add_option("--seed", vlm->seed, "Seed of the random weights");
  cmd->add_option("--out", vlm->out, "Write the figures as JSON here");
  cmd->callback([vlm] {
    int status = vlm::run_vlm_bench(*vlm);
    if (status != 0) throw CLI::RuntimeError(status);
  });

  auto plan = std::make_shared<PlanBenchOptions>();
  cmd = bench->add_subcommand("plan", "One SGDrive inference frame with random weights on the CPU (docs/reference/sgdrive.md §10): "
                                      "ms and share of ViT, query encoder, prefill, query extraction, planner "
                                      "context and each DDIM step; token count, sgemm-bound estimate, peak RSS");
  cmd->add_option("--config", plan->config, "SGDrive config: tiny, sgdrive-2b or a JSON file")->capture_default_str();
  cmd->add_option("--threads", plan->threads, "Intra-op threads (0 = one, as the agent runs; OpenBLAS uses every core)");
  cmd->add_option("--repeats", plan->repeats, "Timed frames (the fastest is shown)")->capture_default_str();
  cmd->add_option("--warmup", plan->warmup, "Run one untimed frame first")->capture_default_str();
  cmd->add_option("--tiles-per-frame", plan->tiles_per_frame,
                  "Tiles per camera frame (0 = the config's tiling of a 1920x1080 frame)")->capture_default_str();
  cmd->add_option("--vit-tiles", plan->vit_tiles,
                  "Tiles actually run through the ViT, its time scaled to the frame's tiles (0 = all)")
      ->capture_default_str();
  cmd->add_option("--text-tokens", plan->text_tokens, "Prompt tokens that are neither image rows nor queries")
      ->capture_default_str();
  cmd->add_flag("--streaming", plan->streaming,
                "Encode only the newest camera frame's tiles: the 3 history frames' image embeddings are reused from "
                "the frames before (driving a log frame by frame)");
  cmd->add_option("--seed", plan->seed, "Seed of the random weights and inputs");
  cmd->add_option("--out", plan->out, "Write the figures as JSON here");
  cmd->callback([plan] {
    int status = run_plan_bench(*plan);
    if (status != 0) throw CLI::RuntimeError(status);
  });

  auto train = std::make_shared<TrainBenchOptions>();
  cmd = bench->add_subcommand("train", "One SGDrive stage-1b training step with random weights and a synthetic batch "
                                       "on the CPU: forward, backward and AdamW seconds, parameter-state GB, peak RSS. "
                                       "--llm-layers truncates the LLM so a model too large for the machine can be "
                                       "measured at two depths and extended per layer");
  cmd->add_option("--config", train->config, "SGDrive run config: tiny, sgdrive-2b or a JSON file")->capture_default_str();
  cmd->add_option("--threads", train->threads, "Intra-op threads (0 = one, as training runs; OpenBLAS uses every core)");
  cmd->add_option("--steps", train->steps, "Training steps (the first warms up; the fastest other one is shown)")
      ->capture_default_str();
  cmd->add_option("--batch-size", train->batch_size, "Samples per step (0 = the config's stage1b.batch_size)")
      ->capture_default_str();
  cmd->add_option("--tiles-per-frame", train->tiles_per_frame,
                  "Tiles per camera frame (0 = the config's tiling of a 1920x1080 frame)")->capture_default_str();
  cmd->add_option("--text-tokens", train->text_tokens, "Prompt tokens that are neither image rows nor queries")
      ->capture_default_str();
  cmd->add_option("--answer-tokens", train->answer_tokens, "Labelled answer tokens (the trajectory text)")
      ->capture_default_str();
  cmd->add_option("--llm-layers", train->llm_layers, "Run the first N decoder layers only (0 = all)")
      ->capture_default_str();
  cmd->add_option("--shard-ranks", train->shard_ranks,
                  "Measure rank 0 of an N-rank job with --shard-optimizer (ZeRO stage 1): AdamW's moments for its "
                  "1/N share of the parameters only (the broadcast to the other ranks is not run)")
      ->check(CLI::Range(1, 65536))
      ->capture_default_str();
  cmd->add_option("--seed", train->seed, "Seed of the random weights and inputs");
  cmd->add_option("--out", train->out, "Write the figures as JSON here");
  cmd->callback([train] {
    int status = run_train_bench(*train);
    if (status != 0) throw CLI::RuntimeError(status);
  });
}

}  // namespace sgdrive::cli
