// The short-term goal of SGDrive's goal query (docs/reference/sgdrive.md §6.3): the (x, y) of the last (8th, t+4 s)
// ground-truth waypoint in the current ego frame; no heading.
#pragma once

#include "geometry/se2.h"
#include "scene/scene.h"

namespace sgdrive {

constexpr int kGoalWaypoint = 8;  // 1-based: the waypoint at 8 × 0.5 s = 4 s

// An Error when the trajectory has fewer than kGoalWaypoint poses.
Vec2 goal_target(const Trajectory& future);

}  // namespace sgdrive
