// One SGDrive stage-1 sample from a Scene (docs/reference/sgdrive.md §9.2): the model inputs (front-camera
// frames, ego vectors, history, chat turns) and every training target (trajectory, occupancy and
// safety-critical agents at t and t+n, goal, the frame's QA pairs). Torch-free: plain arrays for
// the tensor code of model/ and train/ to wrap.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "common/config.h"
#include "common/image.h"
#include "features/agent_targets.h"
#include "features/ego_inputs.h"
#include "features/occupancy_target.h"
#include "features/prompt.h"
#include "scene/dataset.h"
#include "scene/scene.h"

namespace sgdrive {

// The §11 switches that shape inputs and targets.
struct FeatureConfig {
  int num_frames = 4;              // front-camera frames, the newest of the 4 history frames (§2.1)
  std::string camera = "cam_f0";
  QueryCounts queries;             // world/dream placeholders; a zero group builds no target
  // §6.1 step 3, §6.2: the future frame is current + 2·future_idx (the dataset builder steps 2
  // NAVSIM frames, 1 s, per index); the window's 10 future frames allow 1–5.
  int future_idx = 1;
  OccupancyGridConfig occupancy;
  AgentTargetConfig agents;
  // The released code voxelises the future cloud as stored, i.e. in the future frame's own ego
  // frame, under the current frame's corridor (§6.1 step 3). true re-expresses it in the current
  // ego frame, where the corridor is drawn.
  bool future_cloud_in_current_frame = false;
};
void read_config(ConfigReader& reader, FeatureConfig& config);

// Scene-relative index of the t+n frame.
int future_frame_index(const FeatureConfig& config);

struct WorldSample {
  std::string token;
  std::vector<Image> images;                           // num_frames front-camera images, oldest first
  std::array<float, kWorldEgoDim> ego{};               // world-query encoder input (§2.3)
  std::array<float, kPlannerStatusDim> status{};       // planner status (§2.3)
  std::array<float, kHistoryDim> history{};            // 4 poses × (x, y, ψ) (§2.4)
  std::vector<ChatTurn> conversation;                  // system, user, assistant (§2.5)
  Trajectory future;                                   // 8 GT poses, current ego frame
  std::vector<float> future_normalized;                // the planner's target (§2.6), 8 × 3
  OccupancyGrid occupancy, occupancy_future;           // empty (0 cells) when the group is off
  std::vector<AgentTarget> agents, agents_future;      // empty when the group is off
  Vec2 goal;                                           // (§6.3)
  std::vector<QAPair> qa;                              // the current frame's QA pairs (§9.1)
};

// The model inputs alone (images, ego vectors, history, the prompt without its answer) from the
// scene's 4 history frames: what inference has. Needs the cameras of the last num_frames frames.
WorldSample world_inputs(const Scene& scene, const FeatureConfig& config);

// Needs the camera images of the last num_frames history frames and, when an occupancy group is
// on, the LiDAR of the current and the future frame; anything missing, or a non-finite ego pose,
// is an Error naming the scene and frame. The future groups are built only with
// queries.dream_world. Both occupancy grids use the current frame's GT corridor (§6.1 step 3); the
// agent trajectory filter uses the GT path (origin + 8 poses) in each annotated frame's ego frame.
WorldSample build_world_sample(const Scene& scene, const FeatureConfig& config);

// The scene of `token` with exactly the sensors build_world_sample reads.
Scene load_world_sample_scene(const Dataset& dataset, const std::string& token, const FeatureConfig& config);

}  // namespace sgdrive
