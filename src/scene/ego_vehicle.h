// The ego vehicle: nuPlan's "pacifica" parameters (docs/reference/navsim.md §3.3), shared by the world's expert,
// the sensors' mounting and the scorer's footprint.
#pragma once

#include "geometry/box.h"

namespace sgdrive::ego_vehicle {

constexpr double kWidth = 2.297;
constexpr double kFrontLength = 4.049;       // rear axle -> front bumper
constexpr double kRearLength = 1.127;        // rear axle -> rear bumper
constexpr double kLength = kFrontLength + kRearLength;
constexpr double kHalfLength = kLength / 2;
constexpr double kRearAxleToCenter = kHalfLength - kRearLength;  // 1.461
constexpr double kWheelBase = 3.089;
constexpr double kHeight = 1.777;

// Footprint of the ego whose rear axle is at `rear_axle`.
inline OrientedBox footprint(const SE2& rear_axle) {
  return {SE2(rear_axle.apply({kRearAxleToCenter, 0}), rear_axle.heading), kLength, kWidth};
}

}  // namespace sgdrive::ego_vehicle
