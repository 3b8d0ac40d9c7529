#include "agents/simple_agents.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "metrics/pdm_closed.h"
#include "metrics/scorer.h"
#include "simworld/generate.h"

namespace sgdrive {
namespace {

// 14 frames driving north (+y) 2 m per frame; frame i at (0, 2i), heading π/2, so in the current
// frame (i = 3) frame i lies at x = 2(i − 3), y = 0.
Scene northbound_scene() {
  Scene scene;
  scene.metadata.token = "north";
  for (int i = 0; i < Scene::kNumFrames; ++i) {
    Frame f;
    f.ego.pose = SE2(0, 2 * i, M_PI / 2);
    f.ego.velocity = {3.0 + i, 4.1};
    f.ego.acceleration = {0.5 * i, -0.1};
    f.command = i == Scene::kCurrentFrame ? DrivingCommand::left : DrivingCommand::forward;
    scene.frames.push_back(f);
  }
  return scene;
}

TEST(AgentInput, HistoryRelativeToTheCurrentPoseAndNothingElse) {
  AgentInput in = agent_input(northbound_scene());
  EXPECT_EQ(in.token, "north");
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(in.ego[i].pose.x, 2.0 * (i - 3), 1e-12);
    EXPECT_NEAR(in.ego[i].pose.y, 0, 1e-12);
    EXPECT_NEAR(in.ego[i].pose.heading, 0, 1e-12);
    EXPECT_EQ(in.ego[i].velocity.x, 3.0 + i);  // logged vehicle-frame values
    EXPECT_EQ(in.ego[i].acceleration.x, 0.5 * i);
    // ... held in float32, as NAVSIM's AgentInput holds them (docs/reference/navsim.md §12).
    EXPECT_EQ(in.ego[i].acceleration.y, double(-0.1f));
    EXPECT_EQ(in.ego[i].velocity.y, double(4.1f));
    EXPECT_NE(in.ego[i].acceleration.y, -0.1);
  }
  EXPECT_EQ(in.current().command, (std::array<float, 4>{1, 0, 0, 0}));  // left
  EXPECT_EQ(in.ego[0].command, (std::array<float, 4>{0, 1, 0, 0}));     // forward
  EXPECT_EQ(in.sensors.size(), 4u);
}

TEST(ConstantVelocity, StraightAheadAtTheCurrentSpeed) {
  ConstantVelocityAgent agent;
  EXPECT_FALSE(agent.privileged());
  Scene scene = northbound_scene();
  scene.frames[Scene::kCurrentFrame].ego.velocity = {3, 4};  // |v| = 5 m/s
  Trajectory t = plan_scene(agent, scene);
  ASSERT_EQ(t.poses.size(), 8u);
  EXPECT_EQ(t.interval_s, 0.5);
  for (int k = 1; k <= 8; ++k) {
    EXPECT_DOUBLE_EQ(t.poses[k - 1].x, 2.5 * k);
    EXPECT_EQ(t.poses[k - 1].y, 0);
    EXPECT_EQ(t.poses[k - 1].heading, 0);
  }
  EXPECT_THROW(agent.plan_privileged(scene, MetricCache{}), Error);  // it may not read the future
}

TEST(Human, ReplaysTheLoggedFutureAndIsPrivileged) {
  HumanAgent agent;
  EXPECT_TRUE(agent.privileged());
  Scene scene = northbound_scene();
  const MetricCache no_cache;  // the human reads the scene only (this one has no map to cache)
  EXPECT_THROW(plan_scene(agent, scene), Error);  // privileged: needs the metric cache
  Trajectory t = plan_scene(agent, scene, no_cache);
  ASSERT_EQ(t.poses.size(), 8u);
  for (int k = 1; k <= 8; ++k) {
    EXPECT_NEAR(t.poses[k - 1].x, 2.0 * k, 1e-12);
    EXPECT_NEAR(t.poses[k - 1].y, 0, 1e-12);
  }
  EXPECT_THROW(agent.plan(agent_input(scene)), Error);
  scene.frames.resize(8);  // only 4 future frames
  EXPECT_THROW(plan_scene(agent, scene, no_cache), Error);
}

TEST(Agents, FactoryKnowsItsNames) {
  EXPECT_EQ(make_simple_agent("human")->name(), "human");
  EXPECT_EQ(make_simple_agent("pdm_closed")->name(), "pdm_closed");
  EXPECT_EQ(make_simple_agent("constant_velocity")->name(), "constant_velocity");
  try {
    make_simple_agent("transfuser");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("transfuser"), std::string::npos);
  }
}

// A scene of a simulated log in a generated town (traffic, a route, a map).
Scene generated_scene() { return simulated_scene(4242, "agents-town", 17); }

TEST(PdmClosedAgent, SubmitsTheCachedReferenceEveryHalfSecond) {
  PdmClosedAgent agent;
  EXPECT_TRUE(agent.privileged());  // it reads the map and the true agents
  const Scene scene = generated_scene();
  EXPECT_THROW(agent.plan(agent_input(scene)), Error);
  MetricCache cache = build_metric_cache(scene, NavsimVersion::v1);
  EXPECT_THROW(plan_scene(agent, scene, cache), Error);  // no reference in the cache yet
  add_pdm_closed_reference(scene, cache);
  const Trajectory t = plan_scene(agent, scene, cache);
  ASSERT_EQ(cache.reference_trajectory.size(), 51u);
  ASSERT_EQ(t.poses.size(), 8u);
  EXPECT_EQ(t.interval_s, 0.5);
  // Pose k is reference state 5k (t = 0.5 k s) seen from the current rear axle: rotate the world
  // offset by −heading.
  const SE2 o = scene.current().ego.pose;
  for (int k = 1; k <= 8; ++k) {
    const EgoState& s = cache.reference_trajectory[size_t(5 * k)];
    EXPECT_EQ(s.time_us, scene.current().timestamp_us + 500000 * k);
    const double dx = s.x - o.x, dy = s.y - o.y;
    EXPECT_NEAR(t.poses[k - 1].x, std::cos(o.heading) * dx + std::sin(o.heading) * dy, 1e-9) << k;
    EXPECT_NEAR(t.poses[k - 1].y, -std::sin(o.heading) * dx + std::cos(o.heading) * dy, 1e-9) << k;
    EXPECT_NEAR(std::remainder(t.poses[k - 1].heading - (s.heading - o.heading), 2 * M_PI), 0, 1e-9) << k;
  }
  // Scored against the reference it was sampled from, it progresses as far (EP ≈ 1, §5), unless
  // the reference itself is masked (a collision or leaving the road).
  const PdmResult result = score_proposals(cache, {t});
  ASSERT_TRUE(result.reference_available);
  if (result.reference.sub.no_collision * result.reference.sub.drivable_area > 0) {
    EXPECT_GT(result.proposals[0].sub.ego_progress, 0.95);
  }
}

}  // namespace
}  // namespace sgdrive
