// PDM-Closed (docs/reference/navsim.md §9) on the hand-built road of pdm_test_road.h: the ego drives east on
// lane 11 (y = −2, between y = −4 and 0) with its rear axle at x = 0. Expected values are worked
// out by hand from the IDM definition in §9.
#include "metrics/pdm_closed.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "common/error.h"
#include "common/rng.h"
#include "pdm_test_road.h"
#include "scene/ego_vehicle.h"
#include "simworld/generate.h"
#include "simworld/simulation.h"
#include "simworld/town.h"

namespace sgdrive {
namespace {

using pdm_test::object;
using pdm_test::rectangle;
using pdm_test::road_cache;

constexpr double kSpeedLimit = 15;
constexpr double kEgoSpeed = 10;

PdmClosedInput road_input(std::vector<WorldObject> objects = {},
                          std::vector<OccupancyMap::RedLight> red_lights = {}) {
  PdmClosedInput input;
  input.ego.y = -2;
  input.ego.vx = kEgoSpeed;
  input.ego.time_us = 7000000;
  input.speed_limit_mps = kSpeedLimit;
  input.objects = std::move(objects);
  input.red_lights = std::move(red_lights);
  return input;
}

// PDM-Closed on the road: a cache whose observation is the forecast of `input`.
std::vector<EgoState> plan(const PdmClosedInput& input) {
  MetricCache cache = road_cache({});
  cache.centerline = DiscretePath(discrete_states(Polyline({{-100, -2}, {200, -2}})));
  cache.observation = pdm_closed_forecast(input);
  return pdm_closed_trajectory(input, cache);
}

double speed_between(const std::vector<EgoState>& s, int i) { return (s[i + 1].x - s[i].x) / 0.1; }

TEST(PdmClosed, EmptyRoadFollowsTheCenterlineAtTheSpeedLimit) {
  std::vector<EgoState> traj = plan(road_input());
  ASSERT_EQ(traj.size(), 51u);
  for (size_t i = 0; i < traj.size(); ++i) {
    ASSERT_TRUE(std::isfinite(traj[i].x) && std::isfinite(traj[i].heading));
    EXPECT_EQ(traj[i].time_us, 7000000 + int64_t(i) * 100000);
    EXPECT_NEAR(traj[i].y, -2, 1e-9);  // the centerline, not a ±1 m copy
    EXPECT_NEAR(traj[i].heading, 0, 1e-12);
    EXPECT_EQ(traj[i].vx, 0);          // unsimulated states carry no velocity
  }
  EXPECT_NEAR(traj[0].x, 0, 1e-12);
  // Step 1 moves at the start speed but brakes (zero leader → gap s0 → −b): v1 = 10 − 0.3.
  EXPECT_NEAR(speed_between(traj, 0), kEgoSpeed, 1e-9);
  EXPECT_NEAR(speed_between(traj, 1), kEgoSpeed - 0.3, 1e-9);
  // Step 2 searches the leader (none: path end at 200 m, l_rear 2.588): with v = 9.7,
  // x = 1 (progress of state 1), s* = 1 + 14.55 + 9.7²/(2√4.5) = 26.64, gap = 196.41: acc = 1.5(1 − (9.7/15)^10 − 0.0184).
  double acc2 = 1.5 * (1 - std::pow(9.7 / 15, 10) - std::pow((1 + 9.7 * 1.5 + 9.7 * 9.7 / (2 * std::sqrt(4.5))) /
                                                                   (200 - 1.0 - 2.588), 2));
  EXPECT_NEAR(speed_between(traj, 2), 9.7 + 0.1 * acc2, 1e-9);
  // Then it accelerates towards 15 m/s: above 0.8 × 15 = 12 m/s, so the 1.0 policy was chosen.
  for (int i = 2; i < 45; ++i) EXPECT_GT(speed_between(traj, i + 1), speed_between(traj, i)) << i;
  EXPECT_GT(speed_between(traj, 49), 12.5);
  EXPECT_LT(speed_between(traj, 49), kSpeedLimit);
}

TEST(PdmClosed, StopsBehindAStoppedVehicle) {
  // Parked car at x = 25 on the centerline: its rear is at 22.7, 18.65 m ahead of the ego front.
  std::vector<EgoState> traj = plan(road_input({object("parked", AgentClass::vehicle, {25, -2})}));
  ASSERT_EQ(traj.size(), 51u);
  for (const EgoState& s : traj) EXPECT_LT(s.x + ego_vehicle::kFrontLength, 22.7);
  EXPECT_LT(speed_between(traj, 49), 0.5);  // (almost) stopped at the end
}

TEST(PdmClosed, StopsBeforeARedLight) {
  // Red lane connector from x = 25 to 40 across the eastbound lanes.
  std::vector<EgoState> traj = plan(road_input({}, {{77, rectangle(25, -4, 40, 4)}}));
  for (const EgoState& s : traj) EXPECT_LT(s.x + ego_vehicle::kFrontLength, 25);
  EXPECT_LT(speed_between(traj, 49), 0.5);
}

TEST(PdmClosed, AMovingLeaderIsFollowed) {
  // A car at 15 m/s from 30 m ahead pulls away: the ego is not held back by it and speeds up.
  std::vector<EgoState> traj = plan(road_input({object("lead", AgentClass::vehicle, {30, -2}, {15, 0})}));
  EXPECT_GT(speed_between(traj, 49), 11);
}

TEST(PdmClosedForecast, ConstantVelocityEvery200Ms) {
  PdmClosedInput input = road_input({object("car", AgentClass::vehicle, {30, -2}, {5, 0}),
                                     object("reverse", AgentClass::vehicle, {50, 2}, {-2, 0}),
                                     object("cone", AgentClass::traffic_cone, {20, 2}, {}, 0.5, 0.5),
                                     object("far", AgentClass::vehicle, {150, -2}),
                                     object("touching", AgentClass::vehicle, {-3, -2})});
  Observation forecast = pdm_closed_forecast(input);
  ASSERT_EQ(forecast.steps.size(), 51u);
  const OccupancyMap& step0 = forecast.steps[0];
  // "far" is beyond 100 m of the box centre (1.461, −2); "touching" overlaps the initial footprint.
  ASSERT_EQ(step0.objects().size(), 3u);
  EXPECT_EQ(step0.token(0), "cone");  // nearest first
  EXPECT_EQ(step0.token(1), "car");
  EXPECT_EQ(step0.token(2), "reverse");
  // Step 3 uses the 0.2 s map; a backwards velocity moves the box backwards, not forwards.
  const OccupancyMap& step3 = forecast.steps[3];
  EXPECT_NEAR(step3.objects()[1].box.center.x, 31, 1e-12);
  EXPECT_NEAR(step3.objects()[2].box.center.x, 49.6, 1e-12);
  EXPECT_NEAR(step3.objects()[0].box.center.x, 20, 1e-12);
  EXPECT_NEAR(forecast.steps[50].objects()[1].box.center.x, 55, 1e-9);
}

TEST(PdmClosed, ARedLightTheEgoIsFullyInsideIsNoLeader) {
  // The footprint (x −1.127 … 4.049, y −3.15 … −0.85) lies inside x −10 … 10, y −4 … 0: the light
  // is on PDM-Closed's initial-collision list. It stays in the forecast (v2's TLC sees it) but the
  // leader search skips it: the ego drives on as on the empty road.
  PdmClosedInput inside = road_input({}, {{1, rectangle(-10, -4, 10, 0)}});
  EXPECT_EQ(pdm_closed_forecast(inside).steps[0].red_lights().size(), 1u);
  EXPECT_GT(speed_between(plan(inside), 49), 12.5);
  // Only partly inside (the light spans x 2 … 40): a leader at distance 0 whose centroid (x = 21)
  // stays ahead of the rear axle, which stops within 10² / (2 · 3) = 16.7 m at −3 m/s².
  PdmClosedInput partly = road_input({}, {{1, rectangle(2, -4, 40, 0)}});
  EXPECT_LT(speed_between(plan(partly), 49), 0.5);
}

TEST(PdmClosed, AV2CacheSelectsWithTheV2Scorer) {
  // The ego fully inside a red light: v2's TLC is 0 for all 15 proposals, so every pdm_score is 0
  // and the first proposal (centerline, 0.2 × 15 = 3 m/s target) wins the tie; v1 ignores red
  // lights and picks the fastest (1.0 policy, above 12 m/s at the end, as on the empty road).
  PdmClosedInput input = road_input({}, {{1, rectangle(-10, -4, 10, 0)}});
  MetricCache cache = road_cache({}, {}, NavsimVersion::v2);
  cache.centerline = DiscretePath(discrete_states(Polyline({{-100, -2}, {200, -2}})));
  cache.observation = pdm_closed_forecast(input);
  const std::vector<EgoState> v2 = pdm_closed_trajectory(input, cache);
  const std::vector<EgoState> first = pdm_closed_proposals(input, cache.centerline, cache.observation)[0];
  for (size_t i = 0; i < v2.size(); ++i) EXPECT_EQ(v2[i].x, first[i].x) << i;
  EXPECT_LT(speed_between(v2, 49), 3.5);
  EXPECT_GT(speed_between(plan(input), 49), 12.5);
}

TEST(PdmClosed, RejectsAMissingCenterline) {
  PdmClosedInput input = road_input();
  MetricCache cache = road_cache({});
  cache.observation = pdm_closed_forecast(input);
  EXPECT_THROW(pdm_closed_trajectory(input, cache), Error);
}

// Scene windows 0, 1, 2 (of kNumFrames frames each) of one simulated log in a generated town.
std::vector<Scene> generated_scenes() {
  std::shared_ptr<Map> map = generate_town(TownConfig{}, 4242, "pdm-closed-town");
  SimulationConfig config;
  config.duration_s = 3 * Scene::kNumFrames * 0.5;
  config.warmup_s = 2;
  SimulatedLog log = simulate_log(*map, config, Rng(17));
  std::vector<Scene> scenes(3);
  for (int w = 0; w < 3; ++w) {
    scenes[w].map = map;
    for (int k = 0; k < Scene::kNumFrames; ++k) {
      int frame = w * Scene::kNumFrames + k;
      scenes[w].frames.push_back(record_frame(log.frames.at(frame), make_token(frame), 80));
    }
    scenes[w].metadata.token = scenes[w].current().token;
  }
  return scenes;
}

TEST(PdmClosed, ReferenceOfGeneratedScenes) {
  for (const Scene& scene : generated_scenes()) {
    MetricCache cache = build_metric_cache(scene, NavsimVersion::v1);
    size_t ground_truth_objects = cache.observation.steps[0].objects().size();
    auto start = std::chrono::steady_clock::now();
    add_pdm_closed_reference(scene, cache);
    double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    std::printf("PDM-Closed on scene %s: %.1f ms, %zu objects\n", scene.metadata.token.c_str(), ms,
                ground_truth_objects);

    const std::vector<EgoState>& ref = cache.reference_trajectory;
    ASSERT_EQ(ref.size(), 51u);
    for (size_t i = 0; i < ref.size(); ++i) {
      ASSERT_TRUE(std::isfinite(ref[i].x) && std::isfinite(ref[i].y) && std::isfinite(ref[i].heading));
      EXPECT_EQ(ref[i].time_us, scene.current().timestamp_us + int64_t(i) * 100000);
    }
    // It starts at the rear axle's projection on one of the three paths (at most ~1 m off the
    // centerline, which passes near the ego), and never moves backwards along the centerline.
    EXPECT_LT(distance({ref[0].x, ref[0].y}, scene.current().ego.pose.position()), 3);
    for (size_t i = 1; i < ref.size(); ++i)
      EXPECT_GE(cache.centerline.line().project({ref[i].x, ref[i].y}).s, cache.centerline.line().project({ref[i - 1].x, ref[i - 1].y}).s - 1e-6);
    // The ground-truth observation is back in place.
    ASSERT_EQ(cache.observation.steps.size(), 51u);
    EXPECT_EQ(cache.observation.steps[0].objects().size(), ground_truth_objects);

    // PDM-Closed plans against its own forecast, so a v2 cache (41 steps, red lights, initial
    // overlaps removed) has the same 15 proposals; its v2 scorer picks one of them.
    MetricCache v2 = build_metric_cache(scene, NavsimVersion::v2);
    add_pdm_closed_reference(scene, v2);
    const PdmClosedInput input = pdm_closed_input(scene, cache);
    const auto proposals = pdm_closed_proposals(input, cache.centerline, pdm_closed_forecast(input));
    auto is_a_proposal = [&](const std::vector<EgoState>& chosen) {
      return std::any_of(proposals.begin(), proposals.end(), [&](const std::vector<EgoState>& p) {
        return std::equal(p.begin(), p.end(), chosen.begin(), chosen.end(), [](const EgoState& a, const EgoState& b) {
          return a.x == b.x && a.y == b.y && a.heading == b.heading;
        });
      });
    };
    EXPECT_TRUE(is_a_proposal(ref));
    EXPECT_TRUE(is_a_proposal(v2.reference_trajectory));
  }
}

}  // namespace
}  // namespace sgdrive
