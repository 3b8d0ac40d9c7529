// NAVSIM's kinematic bicycle about the rear axle with first-order actuator lags (docs/reference/navsim.md §3.5).
#pragma once

#include "metrics/ego_state.h"
#include "metrics/lqr.h"

namespace sgdrive {

// §3.5 parameters.
constexpr double kMaxSteeringAngle = M_PI / 3;
constexpr double kAccelerationTimeConstant_s = 0.2;
constexpr double kSteeringTimeConstant_s = 0.05;

// One explicit-Euler step of dt seconds: the pose moves with the old speed and steering angle,
// then speed and steering take the lagged commands. The result is stamped time_us + dt.
EgoState propagate_bicycle(const EgoState& state, const TrackerCommand& command, double dt = 0.1);

}  // namespace sgdrive
