#include "train/sgdrive_inference.h"

#include "features/ego_inputs.h"
#include "features/prompt.h"

#include <string_view>

namespace sgdrive {
namespace {

torch::Tensor row_tensor(const float* values, int64_t n) { return torch::from_blob(const_cast<float*>(values), {1, n}).clone(); }

// A Scene holding only what an agent may see: the 4 history frames, poses relative to the current one.
Scene history_scene(const AgentInput& input) {
  Scene scene;
  scene.metadata.token = input.token;
  for (int i = 0; i < Scene::kNumHistoryFrames; ++i) {
    Frame f;
    const AgentEgoStatus& e = input.ego[size_t(i)];
    f.ego.pose = e.pose;
    f.ego.velocity = e.velocity;
    f.ego.acceleration = e.acceleration;
    f.command = command_from_one_hot(e.command);
    if (size_t(i) < input.sensors.size()) f.sensors = input.sensors[size_t(i)];
    scene.frames.push_back(std::move(f));
  }
  return scene;
}

}  // namespace

SensorRequest world_sensors(const FeatureConfig& f) {
  SensorRequest request{{f.camera}, false, {}};
  for (int k = Scene::kNumHistoryFrames - f.num_frames; k < Scene::kNumHistoryFrames; ++k) request.frames.push_back(k);
  return request;
}

WorldSample agent_world_sample(const AgentInput& input, const FeatureConfig& features) {
  return world_inputs(history_scene(input), features);
}

world_model::WorldBatch prompt_batch(const WorldRun& world, const std::vector<const WorldSample*>& samples) {
  const world_model::BatchFormat format = batch_format(world.config, world.tokenizer, true);
  std::vector<world_model::WorldExample> examples;
  for (const WorldSample* s : samples) examples.push_back(world_model::trajectory_example(*s, format));
  std::vector<const world_model::WorldExample*> batch;
  for (const world_model::WorldExample& e : examples) batch.push_back(&e);
  return world_model::make_world_batch(batch, format, false);
}

torch::Tensor FrameEmbeddings::encode(vlm::InternVLImpl& vlm, const torch::Tensor& pixel_values, int frames) {
  require(frames > 0 && pixel_values.size(0) % frames == 0, "{} tiles do not split into {} frames", pixel_values.size(0),
          frames);
  const int64_t tiles = pixel_values.size(0) / frames;
  std::vector<torch::Tensor> out;
  for (int64_t f = 0; f < frames; ++f) {
    const torch::Tensor frame = pixel_values.narrow(0, f * tiles, tiles).contiguous();
    const uint64_t key = std::hash<std::string_view>()(
        std::string_view(static_cast<const char*>(frame.data_ptr()), size_t(frame.numel()) * frame.element_size()));
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      if (const auto it = by_hash_.find(key); it != by_hash_.end()) {
        out.push_back(it->second);
        ++reused_;
        continue;
      }
    }
    out.push_back(vlm.encode_images(frame));
    ++encoded_;
    const std::lock_guard<std::mutex> lock(mutex_);
    if (by_hash_.emplace(key, out.back()).second) order_.push_back(key);
    while (order_.size() > capacity_) {
      by_hash_.erase(order_.front());
      order_.pop_front();
    }
  }
  return torch::cat(out);
}

planner::PlannerInputs planner_inputs(WorldRun& world, const WorldSample& sample, FrameEmbeddings* frames) {
  const world_model::WorldBatch batch = prompt_batch(world, {&sample});
  const torch::Tensor images = frames ? frames->encode(*world.model->vlm, batch.pixel_values, world.config.features.num_frames)
                                      : torch::Tensor();
  return {world.model->forward(batch, nullptr, images, world_model::SGDriveRows::queries).states,
          row_tensor(sample.status.data(), kPlannerStatusDim), row_tensor(sample.history.data(), kHistoryDim)};
}

}  // namespace sgdrive
