// From a submitted trajectory to the 41 reference states the tracker follows (docs/reference/navsim.md §3.1).
#pragma once

#include <vector>

#include "metrics/ego_state.h"
#include "scene/scene.h"

namespace sgdrive {

// Simulation sampling (docs/reference/navsim.md §3.1/§3.4): 41 states, 0..4 s at 0.1 s.
constexpr int kNumSimulationStates = 41;
constexpr double kSimulationInterval_s = 0.1;

// Samples time-ordered knots at int((j·0.1 + t0_s)·1e6) µs, j = 0..40, clipped to the knots' time
// span: linear in time, heading unwrapped over the knots and wrapped back (docs/reference/navsim.md §3.1 step 3).
// Also serves the PDM-Closed reference stored in the metric cache (§3.1 step 4).
std::vector<EgoState> interpolate_states(const std::vector<EgoState>& knots, int64_t t0_us);

// The same interpolation at arbitrary time stamps (clipped to the knots' span); v2's history
// comfort samples the logged past with it (§6 HC).
std::vector<EgoState> interpolate_states_at(const std::vector<EgoState>& knots, const std::vector<int64_t>& times_us);

// The agent's relative poses -> world knots after `current` (stamped t0_us) -> 41 states.
// Throws Error on a non-finite pose or state, an empty trajectory or a non-positive interval.
std::vector<EgoState> resample_trajectory(const EgoState& current, int64_t t0_us,
                                          const Trajectory& trajectory);

}  // namespace sgdrive
