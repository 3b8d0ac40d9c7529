#include "features/ego_inputs.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "features/goal_target.h"

namespace sgdrive {
namespace {

// 14 frames driving north (+y) 2 m per frame: frame i at (0, 2i), heading π/2, so in the current
// frame (i = 3) frame i lies at x = 2(i − 3), y = 0, heading 0.
Scene northbound_scene() {
  Scene scene;
  for (int i = 0; i < Scene::kNumFrames; ++i) {
    Frame f;
    f.ego.pose = SE2(0, 2 * i, M_PI / 2);
    f.ego.velocity = {3, 4};
    f.ego.acceleration = {0.5, -0.1};
    f.command = DrivingCommand::forward;
    scene.frames.push_back(f);
  }
  Frame& now = scene.frames[Scene::kCurrentFrame];
  now.command = DrivingCommand::right;
  now.ego.velocity = {7, -1};
  now.ego.acceleration = {0.25, 0.75};
  return scene;
}

TEST(EgoInputs, WorldVectorIsCommandAccelerationPoseVelocity) {
  auto v = world_ego_vector(northbound_scene());
  std::array<float, 11> expected{0, 0, 1, 0, 0.25f, 0.75f, 0, 0, 0, 7, -1};
  for (int k = 0; k < 11; ++k) EXPECT_NEAR(v[k], expected[k], 1e-6) << k;
}

TEST(EgoInputs, PlannerStatusIsCommandVelocityAcceleration) {
  auto v = planner_status_vector(northbound_scene());
  std::array<float, 8> expected{0, 0, 1, 0, 7, -1, 0.25f, 0.75f};
  EXPECT_EQ(v, expected);
}

TEST(EgoInputs, HistoryIsFourPosesInTheCurrentFrameOldestFirst) {
  auto h = history_vector(northbound_scene());
  std::array<float, 12> expected{-6, 0, 0, -4, 0, 0, -2, 0, 0, 0, 0, 0};
  for (int k = 0; k < 12; ++k) EXPECT_NEAR(h[k], expected[k], 1e-5) << k;
}

TEST(TrajectoryNormalization, BoxCornersMapToMinusOneAndOne) {
  // x ∈ [−1.57, 65.17], y ∈ [−19.68, 22.32], ψ ∈ [−1.67, 1.86] (§2.6 offsets and spans).
  Trajectory t;
  t.poses = {SE2(-1.57, -19.68, -1.67), SE2(65.17, 22.32, 1.86), SE2(31.8, 1.32, 0.095)};
  std::vector<float> n = normalize_trajectory(t);
  std::vector<float> expected{-1, -1, -1, 1, 1, 1, 0, 0, 0};
  ASSERT_EQ(n.size(), expected.size());
  for (size_t k = 0; k < n.size(); ++k) EXPECT_NEAR(n[k], expected[k], 1e-6) << k;
}

TEST(TrajectoryNormalization, InverseRestoresThePoses) {
  Trajectory t;
  for (int k = 1; k <= 8; ++k) t.poses.emplace_back(3.1 * k, -0.7 * k + 0.2, 0.05 * k - 0.1);
  Trajectory back = denormalize_trajectory(normalize_trajectory(t), 0.5);
  ASSERT_EQ(back.poses.size(), 8u);
  EXPECT_EQ(back.interval_s, 0.5);
  for (int k = 0; k < 8; ++k) {
    EXPECT_NEAR(back.poses[k].x, t.poses[k].x, 1e-4);
    EXPECT_NEAR(back.poses[k].y, t.poses[k].y, 1e-4);
    EXPECT_NEAR(back.poses[k].heading, t.poses[k].heading, 1e-5);
  }
  EXPECT_THROW(denormalize_trajectory({0.1f, 0.2f}), Error);
}

TEST(GoalTarget, IsTheEighthWaypointWithoutHeading) {
  Trajectory t;
  for (int k = 1; k <= 8; ++k) t.poses.emplace_back(2.0 * k, 0.5 * k, 0.3);
  EXPECT_EQ(goal_target(t), Vec2(16, 4));
  t.poses.pop_back();
  EXPECT_THROW(goal_target(t), Error);
}

}  // namespace
}  // namespace sgdrive
