#include "features/goal_target.h"

#include "common/error.h"

namespace sgdrive {

Vec2 goal_target(const Trajectory& future) {
  require(future.poses.size() >= static_cast<size_t>(kGoalWaypoint), "goal target: {} future poses, need {}",
          future.poses.size(), kGoalWaypoint);
  return future.poses[kGoalWaypoint - 1].position();
}

}  // namespace sgdrive
