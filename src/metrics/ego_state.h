// The simulated ego state of the NAVSIM scorer (docs/reference/navsim.md §3.2) and the angle convention of its
// numpy code.
#pragma once

#include <cmath>
#include <cstdint>

namespace sgdrive {

// The 11-value state, in the order docs/reference/navsim.md §3.2 uses everywhere, plus its time stamp.
// Pose is the rear axle in world coordinates; velocities and accelerations in the vehicle frame.
struct EgoState {
  double x = 0, y = 0, heading = 0;
  double vx = 0, vy = 0;
  double ax = 0, ay = 0;
  double steering_angle = 0;
  double steering_rate = 0;
  double yaw_rate = 0;
  double yaw_acceleration = 0;
  int64_t time_us = 0;
};

// nuPlan's principal_value: (a + π) mod 2π − π with Python's floored modulo, i.e. [−π, π).
// The tracker and the bicycle wrap with it, so an angle of exactly π maps to −π as in NAVSIM.
inline double principal_value(double angle) {
  constexpr double kTwoPi = 2 * M_PI;
  double r = std::fmod(angle + M_PI, kTwoPi);
  if (r < 0) r += kTwoPi;  // Python's % takes the divisor's sign
  return r - M_PI;
}

// v rounded to the nearest float32, as NAVSIM's float32 arrays hold it (docs/reference/navsim.md §12). Through a
// volatile: GCC 12's SLP vectorizer drops a double -> float -> double round trip done on pairs of
// values at -O2, returning v unrounded.
inline double as_float32(double v) {
  volatile float rounded = static_cast<float>(v);
  return rounded;
}

}  // namespace sgdrive
