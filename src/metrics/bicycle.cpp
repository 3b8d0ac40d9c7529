#include "metrics/bicycle.h"

#include <algorithm>

#include "scene/ego_vehicle.h"

namespace sgdrive {

EgoState propagate_bicycle(const EgoState& state, const TrackerCommand& command, double dt) {
  constexpr double kL = ego_vehicle::kWheelBase;
  // First-order lags on the commands (§3.5).
  double acceleration =
      dt / (dt + kAccelerationTimeConstant_s) * (command.acceleration - state.ax) + state.ax;
  double ideal_steering = dt * command.steering_rate + state.steering_angle;
  double lagged_steering =
      dt / (dt + kSteeringTimeConstant_s) * (ideal_steering - state.steering_angle) +
      state.steering_angle;
  double steering_rate = (lagged_steering - state.steering_angle) / dt;

  EgoState next = state;
  // Pose derivatives from the old speed and steering angle.
  next.x = state.x + state.vx * std::cos(state.heading) * dt;
  next.y = state.y + state.vx * std::sin(state.heading) * dt;
  next.heading =
      principal_value(state.heading + state.vx * std::tan(state.steering_angle) / kL * dt);
  next.vx = state.vx + acceleration * dt;
  next.vy = 0;
  next.steering_angle = std::clamp(state.steering_angle + steering_rate * dt, -kMaxSteeringAngle,
                                   kMaxSteeringAngle);
  next.yaw_rate = next.vx * std::tan(next.steering_angle) / kL;
  next.yaw_acceleration = (next.yaw_rate - state.yaw_rate) / dt;
  next.ax = acceleration;
  next.ay = 0;
  next.steering_rate = steering_rate;
  next.time_us = state.time_us + static_cast<int64_t>(dt * 1e6);
  return next;
}

}  // namespace sgdrive
