// What the SGDrive agent computes for a scene before the planner samples (docs/reference/sgdrive.md §10 steps
// 1–4): the stage-1 features of the history the agent sees, then one prefill of the frozen stage-1
// model for the query states. The stage-2 cache (train/stage2_train.h) stores the same inputs,
// computed from the data set's scene instead of the agent's view: both go through planner_inputs.
#pragma once

#include <atomic>
#include <deque>
#include <mutex>
#include <unordered_map>
#include <vector>

#include "agents/agent.h"
#include "features/sample.h"
#include "model/planner/sgdrive_planner.h"
#include "train/stage1_run.h"

namespace sgdrive {

// The camera frames the stage-1 features read: the last num_frames history frames.
SensorRequest world_sensors(const FeatureConfig& features);

// The stage-1 features of what the agent sees (history frames only: no targets).
WorldSample agent_world_sample(const AgentInput& input, const FeatureConfig& features);

// The samples' trajectory chats with the run's query blocks (§2.5) as one batch; a sample built from
// history alone has no answer, so its chat ends at the assistant header.
world_model::WorldBatch prompt_batch(const WorldRun& world, const std::vector<const WorldSample*>& samples);

// The image embeddings of camera frames seen before, by a 64-bit hash of their tiles' pixels: a log
// driven frame by frame then encodes only its newest frame (the other three were the newest
// before; docs/reference/sgdrive.md §2.1 feeds 4). Each frame is encoded on its own (its tiles as one batch), so
// an embedding taken from here is bit-equal to one computed now, whatever order or thread the
// frames come in. Thread-safe; the oldest entries go first beyond `capacity` frames.
class FrameEmbeddings {
 public:
  explicit FrameEmbeddings(size_t capacity = 64) : capacity_(capacity) {}
  // pixel_values [frames · tiles, 3, S, S] of one sample, frames oldest first → [frames · tiles, T, d].
  torch::Tensor encode(vlm::InternVLImpl& vlm, const torch::Tensor& pixel_values, int frames);
  int64_t encoded() const { return encoded_; }
  int64_t reused() const { return reused_; }

 private:
  size_t capacity_;
  std::mutex mutex_;
  std::unordered_map<uint64_t, torch::Tensor> by_hash_;
  std::deque<uint64_t> order_;
  std::atomic<int64_t> encoded_{0}, reused_{0};
};

// One sample's planner inputs: the frozen stage-1 model's query states ([1, tokens, width] per
// group), the status and history rows ([1, n]). With `frames`, its camera frames' embeddings come
// from there (float-level differences from encoding all frames as one batch, without it).
planner::PlannerInputs planner_inputs(WorldRun& world, const WorldSample& sample, FrameEmbeddings* frames = nullptr);

}  // namespace sgdrive
