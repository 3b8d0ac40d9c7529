// The ego-side model inputs of SGDrive (docs/reference/sgdrive.md §2.3, §2.4, §2.6): the 11-d vector the
// world-query encoder fuses, the 8-d status vector the DiT planner conditions on, the 4-pose
// history, and the planner's [-1, 1] trajectory normalisation. Float32, as the tensors are.
#pragma once

#include <array>
#include <vector>

#include "scene/scene.h"

namespace sgdrive {

// §2.3: command one-hot (left, straight, right, unknown) | acceleration (ax, ay) | current pose
// (x, y, ψ) in the current ego frame (the identity) | velocity (vx, vy). Unnormalised.
constexpr int kWorldEgoDim = 11;
constexpr int kWorldEgoVelocity = kWorldEgoDim - 2;  // where (vx, vy) starts
std::array<float, kWorldEgoDim> world_ego_vector(const Scene& scene);

// §2.3: command one-hot (4) | velocity (2) | acceleration (2). Unnormalised.
constexpr int kPlannerStatusDim = 8;
std::array<float, kPlannerStatusDim> planner_status_vector(const Scene& scene);

// §2.4: the 4 history poses (t−1.5 s … t0) as (x, y, ψ) in the current ego frame, oldest first,
// flattened; the last pose is (0, 0, 0).
constexpr int kHistoryDim = 3 * Scene::kNumHistoryFrames;
std::array<float, kHistoryDim> history_vector(const Scene& scene);

// §2.6: each coordinate mapped affinely so that [lo, lo + span] becomes [-1, 1]:
// x̃ = 2(x + 1.57)/66.74 − 1, ỹ = 2(y + 19.68)/42 − 1, ψ̃ = 2(ψ + 1.67)/3.53 − 1.
// Values outside the box map outside [-1, 1] (no clamping, no angle wrapping).
struct TrajectoryNormalization {
  double x_offset = 1.57, x_span = 66.74;
  double y_offset = 19.68, y_span = 42;
  double heading_offset = 1.67, heading_span = 3.53;
};
// Flat [pose][x, y, ψ], 3 floats per pose.
std::vector<float> normalize_trajectory(const Trajectory& trajectory, const TrajectoryNormalization& n = {});
// The inverse; `values` must hold 3 floats per pose (an Error otherwise).
Trajectory denormalize_trajectory(const std::vector<float>& values, double interval_s = 0.5,
                                  const TrajectoryNormalization& n = {});

}  // namespace sgdrive
