// Closed-loop simulation of proposals: LQR tracker + kinematic bicycle (docs/reference/navsim.md §3.4–§3.5).
#pragma once

#include <vector>

#include "metrics/ego_state.h"
#include "scene/scene.h"

namespace sgdrive {

// 41 simulated states from `current` (index 0, unchanged) following the 41 `reference` states
// (resample_trajectory / interpolate_states). Throws Error on a wrong size or a non-finite pose.
std::vector<EgoState> simulate_trajectory(const EgoState& current,
                                          const std::vector<EgoState>& reference);

// Many proposals of one scene from the same current state (PDM-Closed's 15, the RL stage's 8).
// Each proposal is independent, so results do not depend on `threads` (0 = all cores).
std::vector<std::vector<EgoState>> simulate_trajectories(
    const EgoState& current, const std::vector<std::vector<EgoState>>& references, int threads = 1);

// Resample (§3.1) and simulate an agent's trajectory submitted at t0_us.
std::vector<EgoState> simulate_submission(const EgoState& current, int64_t t0_us,
                                          const Trajectory& trajectory);

}  // namespace sgdrive
