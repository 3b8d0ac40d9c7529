// NAVSIM's batched LQR tracker (docs/reference/navsim.md §3.4): fits speed and curvature profiles to the 41
// reference poses once, then gives one (acceleration, steering rate) command per step.
#pragma once

#include <array>
#include <vector>

#include "metrics/ego_state.h"

namespace sgdrive {

struct TrackerCommand {
  double acceleration = 0;   // m/s², along the vehicle's x axis
  double steering_rate = 0;  // rad/s
};

class LqrTracker {
 public:
  static constexpr int kNumSteps = 40;  // 41 reference poses -> 40 displacements / commands

  // `reference` = the 41 states of resample_trajectory; only x, y, heading are used.
  explicit LqrTracker(const std::vector<EgoState>& reference);

  // The command at step i = 0..39 from the simulated state `state`.
  TrackerCommand command(int step, const EgoState& state) const;

  const std::array<double, kNumSteps>& velocity_profile() const { return velocity_; }
  const std::array<double, kNumSteps>& curvature_profile() const { return curvature_; }

 private:
  std::vector<EgoState> reference_;
  std::array<double, kNumSteps> velocity_{};
  std::array<double, kNumSteps> curvature_{};
};

}  // namespace sgdrive
