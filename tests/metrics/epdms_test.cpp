// NAVSIM v2 (EPDMS) rules, one hand-built scenario each (docs/reference/navsim.md §6, §7), on the straight road
// of pdm_test_road.h: the ego on lane 11 (y = -2) heading +x, the route centerline along y = -2.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "common/error.h"
#include "metrics/collision_metrics.h"
#include "metrics/comfort.h"
#include "metrics/drivable_metrics.h"
#include "metrics/epdms_scorer.h"
#include "metrics/pdm_geometry.h"
#include "metrics/progress.h"
#include "pdm_test_road.h"

namespace sgdrive {
namespace {

using pdm_test::drive;
using pdm_test::object;
using pdm_test::rectangle;
using pdm_test::road_cache;
using pdm_test::straight;

const double kNaN = std::numeric_limits<double>::quiet_NaN();

// The road as a v2 cache: 41 observation steps; the centerline runs on through the intersection.
MetricCache road_v2(const std::vector<WorldObject>& objects = {},
                    const std::vector<OccupancyMap::RedLight>& red_lights = {}) {
  return pdm_test::cruising_cache("road_v2", objects, red_lights, NavsimVersion::v2, 300);
}

// --- TLC ---------------------------------------------------------------------------------------

double tlc(const std::vector<OccupancyMap::RedLight>& lights, Vec2 start) {
  MetricCache cache = road_v2({}, lights);
  return traffic_light_compliance(pdm_geometry(drive(start, {10, 0}), cache), cache);
}

TEST(Epdms, CrossingARedLightFailsTlc) {
  // A red connector polygon across lane 11 at x 30..32: the front bumper (rear axle + 4.049 m)
  // reaches x = 30 at t ≈ 2.6 s.
  EXPECT_EQ(tlc({{99, rectangle(30, -4, 32, 0)}}, {0, -2}), 0);
  // Already inside at t = 0: no exemption (§6).
  EXPECT_EQ(tlc({{99, rectangle(-1, -4, 1, 0)}}, {0, -2}), 0);
}

TEST(Epdms, GreenLightsAndOtherLanesRedPassTlc) {
  EXPECT_EQ(tlc({}, {0, -2}), 1);  // green: no polygon in the observation
  // Red on lane 12 (y from 0.5): the ego's left side is at y = -2 + 1.1485 = -0.85.
  EXPECT_EQ(tlc({{98, rectangle(30, 0.5, 32, 4)}}, {0, -2}), 1);
}

TEST(Epdms, RedLightsAreNotCollisions) {
  MetricCache cache = road_v2({}, {{99, rectangle(30, -4, 32, 0)}});
  std::vector<EgoState> states = drive({0, -2}, {10, 0});
  PdmGeometry geometry = pdm_geometry(states, cache);
  EXPECT_EQ(no_at_fault_collisions(states, geometry, cache), 1);
  EXPECT_EQ(time_to_collision_within_bound(states, geometry, cache), 1);
}

// --- LK ----------------------------------------------------------------------------------------

// 41 states along +x at 1 m per step; `offset` gives each step's rear-axle y above the centerline
// y = -2, `x_of` may move a step elsewhere (e.g. into the intersection at x 200..230).
std::vector<EgoState> lateral_profile(const std::vector<double>& offset, const std::vector<double>& x = {}) {
  std::vector<EgoState> states = drive({0, -2}, {10, 0});
  for (size_t t = 0; t < states.size(); ++t) {
    states[t].y = -2 + (t < offset.size() ? offset[t] : 0);
    if (t < x.size() && !std::isnan(x[t])) states[t].x = x[t];
  }
  return states;
}

double lk(const std::vector<EgoState>& states) {
  MetricCache cache = road_v2();
  return lane_keeping(pdm_geometry(states, cache), cache.centerline.line());
}

TEST(Epdms, LaneKeepingNeedsTwoSecondsOffTheCenterline) {
  // 0.6 m > 0.5 m; the box centre has the rear axle's y when heading along x.
  EXPECT_EQ(lk(lateral_profile(std::vector<double>(21, 0.6))), 0);  // 2.1 s
  EXPECT_EQ(lk(lateral_profile(std::vector<double>(19, 0.6))), 1);  // 1.9 s
  EXPECT_EQ(lk(lateral_profile(std::vector<double>(20, 0.6))), 0);  // exactly ceil(2 / 0.1) = 20 steps
  EXPECT_EQ(lk(lateral_profile(std::vector<double>(41, 0.45))), 1);  // within 0.5 m
  // A return to the centerline resets the counter: 15 + 15 offset steps around one centred step.
  std::vector<double> broken(31, 0.6);
  broken[15] = 0;
  EXPECT_EQ(lk(lateral_profile(broken)), 1);
}

TEST(Epdms, LaneKeepingSkipsIntersectionSteps) {
  // Steps 10..14 sit in the intersection ON the centerline: skipped, so they do not reset the
  // count of 10 + 10 offset steps around them (20 -> 0). Outside the intersection they reset it.
  std::vector<double> offset(25, 0.6), x(25, kNaN);
  for (int t = 10; t < 15; ++t) offset[t] = 0, x[t] = 210;
  EXPECT_EQ(lk(lateral_profile(offset, x)), 0);
  for (int t = 10; t < 15; ++t) x[t] = 100;
  EXPECT_EQ(lk(lateral_profile(offset, x)), 1);
  // Offset steps inside the intersection are not counted either: 15 outside + 10 inside -> 1.
  std::vector<double> long_offset(25, 0.6), x2(25, kNaN);
  for (int t = 15; t < 25; ++t) x2[t] = 210;
  EXPECT_EQ(lk(lateral_profile(long_offset, x2)), 1);
}

// --- DDC ---------------------------------------------------------------------------------------

double ddc(Vec2 start, double speed, NavsimVersion version) {
  MetricCache cache = road_v2();
  return driving_direction_compliance(pdm_geometry(drive(start, {speed, 0}), cache), version);
}

TEST(Epdms, DrivingDirectionThresholdsAsAMultiplier) {
  // On the oncoming lane 21 (centre y = 6) for the whole horizon: the largest 11-sample window
  // holds 11 step lengths of 0.1·v: 1.1·v metres.
  EXPECT_EQ(ddc({0, 6}, 1.5, NavsimVersion::v2), 1);    // 1.65 m < 2
  EXPECT_EQ(ddc({0, 6}, 5, NavsimVersion::v2), 0.5);    // 5.5 m < 6
  EXPECT_EQ(ddc({0, 6}, 6, NavsimVersion::v2), 0);      // 6.6 m
  // 5 m/s on lane 11 into the intersection: the centre (x = 196.461 + 5 t) leaves the route lane
  // at step 8 and stays in the intersection polygon. v1 counts it as oncoming (5.5 m -> 0.5),
  // v2 masks intersection steps.
  EXPECT_EQ(ddc({195, -2}, 5, NavsimVersion::v1), 0.5);
  EXPECT_EQ(ddc({195, -2}, 5, NavsimVersion::v2), 1);
}

// --- TTC window ----------------------------------------------------------------------------------

TEST(Epdms, TtcOnlyLooksAtTheFirst32Steps) {
  // A parked car centred at x = 10 (x 7.7..12.3) on lane 11. The ego stands still until step 31
  // (no TTC check below 0.005 m/s), then drives off at 10 m/s and touches the car at t = 3.5 s.
  // v1 sees it from step 32 (0.9 s projection: front bumper 1 + 4.049 + 9 m); v2 stops at 31.
  std::vector<EgoState> states = drive({0, -2}, {0, 0});
  for (int t = 32; t <= 40; ++t) states[t].x = t - 31, states[t].vx = 10;
  const WorldObject parked = object("parked", AgentClass::vehicle, {10, -2});
  MetricCache v1 = road_cache({parked});
  MetricCache v2 = road_v2({parked});
  EXPECT_EQ(time_to_collision_within_bound(states, pdm_geometry(states, v1), v1), 0);
  EXPECT_EQ(time_to_collision_within_bound(states, pdm_geometry(states, v2), v2), 1);
  // Driving at 10 m/s from the start, v2 sees it too.
  std::vector<EgoState> moving = drive({0, -2}, {10, 0});
  EXPECT_EQ(time_to_collision_within_bound(moving, pdm_geometry(moving, v2), v2), 0);
}

// --- EP ----------------------------------------------------------------------------------------

TEST(Epdms, ProgressNumeratorIsUnmaskedAndClipped) {
  EXPECT_DOUBLE_EQ(ego_progress_score_v2(30, 40), 0.75);
  EXPECT_EQ(ego_progress_score_v2(50, 40), 1);  // more than the best masked progress: clipped
  EXPECT_EQ(ego_progress_score_v2(3, 5), 1);    // best ≤ 5 m: 1, whatever the multipliers
  EXPECT_EQ(ego_progress_score_v2(0, 0), 1);
  EXPECT_DOUBLE_EQ(ego_progress_score_v2(2.5, 5.0001), 2.5 / 5.0001);
  EXPECT_THROW(ego_progress_score_v2(kNaN, 10), Error);
}

// PDM-Closed's 51 reference states along the lane at `speed`, stamped from the cache's t0.
void add_reference(MetricCache& cache, double speed) {
  for (int i = 0; i <= 50; ++i) {
    EgoState s;
    s.x = speed * 0.1 * i, s.y = -2, s.time_us = cache.timestamp_us + i * 100'000;
    cache.reference_trajectory.push_back(s);
  }
}

TEST(Epdms, CollidingAgentShowsItsUnmaskedProgress) {
  // A car parked at x = 40: the agent at 10 m/s hits it (NC = 0), PDM-Closed's 5 m/s reference
  // (~20 m of progress) does not. v1 would mask the agent's EP to 0; v2 divides its unmasked
  // ~40 m by the reference's ~20 m and clips to 1 — and the score is 0 anyway.
  MetricCache cache = road_v2({object("parked", AgentClass::vehicle, {40, -2})});
  add_reference(cache, 5);
  EpdmsResult r = score_proposals_epdms(cache, {straight(10)});
  ASSERT_TRUE(r.reference_available);
  EXPECT_EQ(r.reference.sub.no_collision, 1);
  const EpdmsProposal& p = r.proposals.at(0);
  EXPECT_EQ(p.sub.no_collision, 0);
  EXPECT_EQ(p.sub.ego_progress, 1);
  EXPECT_EQ(p.score, 0);
  EXPECT_EQ(p.pdm_score, 0);
}

TEST(Epdms, CollisionWithoutAReferenceTakesTheFiveMetreBranch) {
  // Alone in its batch the colliding agent's masked progress is 0 ≤ 5 m: EP = 1 (v1: 0).
  EpdmsResult r = score_proposals_epdms(road_v2({object("parked", AgentClass::vehicle, {30, -2})}), {straight(10)});
  EXPECT_EQ(r.proposals[0].sub.no_collision, 0);
  EXPECT_EQ(r.proposals[0].sub.ego_progress, 1);
  EXPECT_EQ(r.proposals[0].score, 0);
}

TEST(Epdms, ProgressAgainstACleanReference) {
  // Without obstacles: the agent at 5 m/s against the 10 m/s reference gets its raw ratio.
  MetricCache cache = road_v2();
  add_reference(cache, 10);
  EpdmsResult r = score_proposals_epdms(cache, {straight(10), straight(5)});
  EXPECT_NEAR(r.proposals[0].sub.ego_progress, 1, 1e-9);
  EXPECT_GT(r.proposals[1].sub.ego_progress, 0.5);
  EXPECT_LT(r.proposals[1].sub.ego_progress, 0.95);
}

// --- HC ----------------------------------------------------------------------------------------

// The 4 logged history frames at 0.5 s from `t0_us`, ax = ax0 + k (k = 0..3), heading 0.
std::vector<EgoState> past(int64_t t0_us, double ax0, double step_ax = 1, int64_t span_extra_us = 0) {
  std::vector<EgoState> states(4);
  for (int k = 0; k < 4; ++k) {
    states[k].x = 5.0 * k;
    states[k].vx = 10;
    states[k].ax = ax0 + step_ax * k;
    states[k].time_us = t0_us + k * 500'000 + (k == 3 ? span_extra_us : 0);
  }
  return states;
}

TEST(Epdms, HistoryIsResampledAt10HzWithoutItsLastSample) {
  std::vector<EgoState> h = history_states(past(10'000'000, 0));
  ASSERT_EQ(h.size(), 14u);  // arange(−1.5, 0, 0.1) = 15 samples, the last dropped
  for (size_t j = 0; j < h.size(); ++j) {
    EXPECT_EQ(h[j].time_us, 10'000'000 + int64_t(j) * 100'000);
    EXPECT_NEAR(h[j].ax, 0.2 * j, 1e-12);  // ax rises by 1 per 0.5 s
    EXPECT_NEAR(h[j].x, 1.0 * j, 1e-9);
    EXPECT_EQ(h[j].yaw_rate, 0);
  }
  // A span a few µs over 1.5 s gives 16 arange samples, 15 kept (§6).
  EXPECT_EQ(history_states(past(10'000'000, 0, 1, 3)).size(), 15u);
}

// 41 calm simulated states: constant speed, heading 0, zero acceleration.
std::vector<EgoState> calm() { return drive({0, -2}, {10, 0}); }

TEST(Epdms, HistoryComfortSeesTheLoggedPast) {
  // The logged past brakes at −5 m/s² (< −4.05): the window-8 fit of the first 8 samples (all −5)
  // returns −5, so HC fails although the simulated states are calm.
  EXPECT_EQ(history_comfort_checks(past(0, -5, 0), calm()).score, 0);
  EXPECT_FALSE(history_comfort_checks(past(0, -5, 0), calm()).lon_acceleration);
  EXPECT_EQ(comfort_checks(calm()).score, 1);
  EXPECT_EQ(history_comfort_checks(past(0, 0, 0), calm()).score, 1);
  EXPECT_EQ(history_comfort_checks({}, calm()).score, 1);  // no history: HC = 1
}

TEST(Epdms, AgentsAndReferenceCarryTheHistoryTheHumanDoesNot) {
  // A past braking at −5 m/s² fails HC for every proposal batched with it — the agent and
  // PDM-Closed's reference, filter or not — but not for the human, scored without history (§6).
  MetricCache cache = road_v2();
  add_reference(cache, 10);
  cache.past_human_states = past(cache.timestamp_us - 1'500'000, -5, 0);
  cache.human_trajectory = straight(10);
  for (bool filter : {false, true}) {
    EpdmsResult r = score_proposals_epdms(cache, {straight(10)}, 1, filter);
    EXPECT_EQ(r.human_filter_applied, filter);
    EXPECT_EQ(r.reference.sub.history_comfort, 0) << filter;
    if (filter) EXPECT_EQ(r.human.history_comfort, 1);
    // The human passes HC, so the filter leaves the agent's 0 alone.
    EXPECT_EQ(r.proposals[0].sub.history_comfort, 0) << filter;
  }
}

TEST(Epdms, HistoryComfortShiftsAccelerationsToTheBoxCentre) {
  // ax = 0 and a constant heading, but a yaw-rate field ω: NAVSIM's shift adds 1.461·ω².
  // ω = 1.5: 3.287 > 2.40 fails; ω = 1.2: 2.104 passes (the heading-based yaw checks ignore ω).
  auto with = [](double omega, double alpha) {
    std::vector<EgoState> s = calm();
    for (EgoState& e : s) e.yaw_rate = omega, e.yaw_acceleration = alpha;
    return s;
  };
  EXPECT_EQ(history_comfort_checks(past(0, 0, 0), with(1.5, 0)).score, 0);
  EXPECT_EQ(history_comfort_checks(past(0, 0, 0), with(1.2, 0)).score, 1);
  EXPECT_EQ(comfort_checks(with(1.5, 0)).score, 1);  // v1 C does not shift
  // + 1.461·α as written: α = 2 gives +2.922 (fails), α = −2 gives −2.922 (passes, > −4.05).
  EXPECT_EQ(history_comfort_checks(past(0, 0, 0), with(0, 2)).score, 0);
  EXPECT_EQ(history_comfort_checks(past(0, 0, 0), with(0, -2)).score, 1);
}

// --- EC ----------------------------------------------------------------------------------------

// 41 states at 0.1 s with constant acceleration `ax` and yaw rate `omega` (heading = omega·t).
std::vector<EgoState> plan(double ax, double omega = 0) {
  std::vector<EgoState> s = calm();
  for (size_t t = 0; t < s.size(); ++t) s[t].ax = ax, s[t].heading = omega * 0.1 * t;
  return s;
}

TEST(Epdms, ExtendedComfortComparesOverlappingPlans) {
  EXPECT_EQ(extended_comfort(plan(0), plan(0), 500'000), 1);      // identical plans
  EXPECT_EQ(extended_comfort(plan(-4), plan(0), 500'000), 0);     // RMS acceleration 4 > 0.7
  EXPECT_EQ(extended_comfort(plan(-0.6), plan(0), 500'000), 1);   // 0.6 ≤ 0.7
  EXPECT_EQ(extended_comfort(plan(0, 0.2), plan(0), 500'000), 0);   // RMS yaw rate 0.2 > 0.1
  EXPECT_EQ(extended_comfort(plan(0, 0.05), plan(0), 500'000), 1);  // 0.05 ≤ 0.1
  // Overlap: the current plan's states 0..35 against the previous plan's 5..40. A previous plan
  // that brakes only in its first 0.5 s agrees with a calm current one.
  std::vector<EgoState> braked_early = plan(0);
  for (int t = 0; t < 5; ++t) braked_early[t].ax = -4;
  EXPECT_EQ(extended_comfort(plan(0), braked_early, 500'000), 1);
  EXPECT_EQ(extended_comfort(braked_early, plan(0), 500'000), 0);
}

TEST(Epdms, ExtendedComfortRejectsBadPairs) {
  EXPECT_THROW(extended_comfort(plan(0), plan(0), 0), Error);
  EXPECT_THROW(extended_comfort(plan(0), plan(0), 600'000), Error);
  std::vector<EgoState> short_plan = plan(0);
  short_plan.pop_back();
  EXPECT_THROW(extended_comfort(plan(0), short_plan, 500'000), Error);
  std::vector<EgoState> nan_plan = plan(0);
  nan_plan[3].ax = kNaN;
  EXPECT_THROW(extended_comfort(nan_plan, plan(0), 500'000), Error);
}

TEST(Epdms, ExtendedComfortPairsEachFrameWithItsPredecessor) {
  const std::vector<EgoState> calm_plan = plan(0), braking_plan = plan(-4);
  // Log a: 0 s calm, 0.5 s calm, 1.0 s braking, 2.0 s calm (1 s after its predecessor); log b:
  // one frame. Given shuffled.
  std::vector<ScoredFrame> frames = {{"a", 1'000'000, &braking_plan}, {"b", 500'000, &calm_plan},
                                     {"a", 0, &calm_plan},            {"a", 2'000'000, &calm_plan},
                                     {"a", 500'000, &calm_plan}};
  std::vector<double> ec = extended_comfort_per_frame(frames);
  ASSERT_EQ(ec.size(), 5u);
  EXPECT_EQ(ec[0], 0);             // braking after calm
  EXPECT_TRUE(std::isnan(ec[1]));  // b: first of its log
  EXPECT_TRUE(std::isnan(ec[2]));  // a at 0 s: no previous frame
  EXPECT_TRUE(std::isnan(ec[3]));  // 1 s gap > 0.55 s
  EXPECT_EQ(ec[4], 1);             // calm after calm
}

// --- aggregation -------------------------------------------------------------------------------

TEST(Epdms, AggregationWithAndWithoutExtendedComfort) {
  EpdmsSubScores s;
  s.no_collision = 0.5, s.drivable_area = 1, s.driving_direction = 1, s.traffic_light = 1;
  s.ego_progress = 0.5, s.time_to_collision = 1, s.lane_keeping = 1, s.history_comfort = 0;
  // weighted without EC: 5·0.5 + 5 + 2 + 0 = 9.5.
  EXPECT_DOUBLE_EQ(epdms_pdm_score(s), 0.5 * 9.5 / 14);
  EXPECT_DOUBLE_EQ(epdms_score(s), 0.5 * 9.5 / 14);  // EC NaN: its weight is dropped
  s.extended_comfort = 1;
  EXPECT_DOUBLE_EQ(epdms_score(s), 0.5 * 11.5 / 16);
  EXPECT_DOUBLE_EQ(epdms_pdm_score(s), 0.5 * 9.5 / 14);  // the scorer's column never has EC
  s.extended_comfort = 0;
  EXPECT_DOUBLE_EQ(epdms_score(s), 0.5 * 9.5 / 16);
  s.driving_direction = 0.5, s.traffic_light = 0;
  EXPECT_EQ(epdms_multiplier(s), 0);
  s.traffic_light = 1;
  EXPECT_DOUBLE_EQ(epdms_score(s), 0.25 * 9.5 / 16);
  s.lane_keeping = 2;
  EXPECT_THROW(epdms_score(s), Error);
}

TEST(Epdms, CleanDriveScoresOne) {
  EpdmsResult r = score_proposals_epdms(road_v2(), {straight(10)});
  const EpdmsProposal& p = r.proposals.at(0);
  EXPECT_FALSE(r.human_filter_applied);  // the hand-built cache has no human trajectory
  EXPECT_EQ(p.sub.no_collision, 1);
  EXPECT_EQ(p.sub.drivable_area, 1);
  EXPECT_EQ(p.sub.driving_direction, 1);
  EXPECT_EQ(p.sub.traffic_light, 1);
  EXPECT_EQ(p.sub.ego_progress, 1);
  EXPECT_EQ(p.sub.time_to_collision, 1);
  EXPECT_EQ(p.sub.lane_keeping, 1);
  EXPECT_EQ(p.sub.history_comfort, 1);
  EXPECT_TRUE(std::isnan(p.sub.extended_comfort));
  EXPECT_DOUBLE_EQ(p.pdm_score, 1);
  EXPECT_DOUBLE_EQ(p.score, 1);
  EXPECT_EQ(p.simulated.size(), 41u);
  EpdmsProposal q = p;
  set_extended_comfort(q, 0);
  EXPECT_DOUBLE_EQ(q.score, 14.0 / 16);
}

// --- human filter ------------------------------------------------------------------------------

TEST(Epdms, HumanZeroReplacesTheAgentsValueByOne) {
  // Ego and human at y = -3.2: the right corners (y = -4.35) are off the road (DAC 0) and the
  // centre is 1.2 m from the centerline for 4 s (LK 0); both drive straight(10).
  MetricCache cache = road_v2();
  cache.ego.pose = SE2(0, -3.2, 0);
  cache.centerline = DiscretePath(discrete_states(Polyline({{-100, -2}, {300, -2}})));
  cache.human_trajectory = straight(10);
  EpdmsResult unfiltered = score_proposals_epdms(cache, {straight(10)}, 1, false);
  EXPECT_EQ(unfiltered.proposals[0].sub.drivable_area, 0);
  EXPECT_EQ(unfiltered.proposals[0].sub.lane_keeping, 0);
  EXPECT_EQ(unfiltered.proposals[0].score, 0);

  EpdmsResult filtered = score_proposals_epdms(cache, {straight(10)});
  ASSERT_TRUE(filtered.human_filter_applied);
  EXPECT_EQ(filtered.human.drivable_area, 0);
  EXPECT_EQ(filtered.human.lane_keeping, 0);
  EXPECT_EQ(filtered.human.history_comfort, 1);  // the human has no history
  EXPECT_EQ(filtered.human.ego_progress, 1);
  const EpdmsProposal& p = filtered.proposals[0];
  EXPECT_EQ(p.sub.drivable_area, 1);
  EXPECT_EQ(p.sub.lane_keeping, 1);
  // The product and the weighted sum use the filtered values (NAVSIM's 2025-09 fix): every
  // sub-score is 1 (EP: the unfiltered masked progress is 0, so the ≤ 5 m branch). The
  // `pdm_score` column keeps the value before the filter, as NAVSIM writes it (docs/reference/navsim.md §12).
  EXPECT_EQ(p.sub.ego_progress, 1);
  EXPECT_DOUBLE_EQ(p.score, 1);
  EXPECT_DOUBLE_EQ(p.pdm_score, 0);
  EXPECT_DOUBLE_EQ(p.pdm_score, unfiltered.proposals[0].pdm_score);
}

TEST(Epdms, HumanHalfCollisionDoesNotTriggerTheFilter) {
  // A cone on lane 11, 30 m ahead: human and agent hit it, NC = 0.5 for both (static object),
  // and both fail TTC. The human's 0.5 leaves the agent's NC alone; its TTC 0 lifts the agent's.
  MetricCache cache = road_v2({object("cone", AgentClass::traffic_cone, {30, -2}, {}, 0.5, 0.5)});
  cache.human_trajectory = straight(10);
  EpdmsResult r = score_proposals_epdms(cache, {straight(10)});
  EXPECT_EQ(r.human.no_collision, 0.5);
  EXPECT_EQ(r.human.time_to_collision, 0);
  const EpdmsProposal& p = r.proposals[0];
  EXPECT_EQ(p.sub.no_collision, 0.5);
  EXPECT_EQ(p.sub.time_to_collision, 1);
  // EP: no reference, best = 0.5 · raw > 5 m, the unmasked raw / best = 2, clipped to 1.
  EXPECT_EQ(p.sub.ego_progress, 1);
  EXPECT_DOUBLE_EQ(p.score, 0.5 * 14 / 14);      // EC empty: denominator 14
  EXPECT_DOUBLE_EQ(p.pdm_score, 0.5 * 9 / 14);   // before the filter: TTC 0 counts
  EpdmsResult unfiltered = score_proposals_epdms(cache, {straight(10)}, 1, false);
  EXPECT_EQ(unfiltered.proposals[0].sub.time_to_collision, 0);
  EXPECT_DOUBLE_EQ(unfiltered.proposals[0].pdm_score, 0.5 * 9 / 14);
}

// --- bad inputs --------------------------------------------------------------------------------

TEST(Epdms, BadInputsAreErrorsNamingTheScene) {
  Trajectory nan = straight(10);
  nan.poses[2].x = kNaN;
  for (const Trajectory& bad : {nan, Trajectory{}}) {
    try {
      score_proposals_epdms(road_v2(), {bad});
      FAIL() << "accepted a bad trajectory";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("road_v2"), std::string::npos) << e.what();
    }
  }
  MetricCache v1 = road_cache({});
  EXPECT_THROW(score_proposals_epdms(v1, {straight(10)}), Error);  // a v1 cache is not a v2 cache
  MetricCache no_route = road_v2();
  no_route.centerline = DiscretePath();
  EXPECT_THROW(score_proposals_epdms(no_route, {straight(10)}), Error);
}

TEST(Epdms, ThreadsDoNotChangeScores) {
  MetricCache cache = road_v2({object("lead", AgentClass::vehicle, {60, -2}, {0.5, 0})});
  cache.human_trajectory = straight(8);
  std::vector<Trajectory> batch;
  for (int i = 0; i < 6; ++i) batch.push_back(straight(4 + 2 * i));
  EpdmsResult one = score_proposals_epdms(cache, batch, 1), two = score_proposals_epdms(cache, batch, 2);
  for (size_t i = 0; i < batch.size(); ++i) {
    EXPECT_EQ(one.proposals[i].score, two.proposals[i].score);
    EXPECT_EQ(one.proposals[i].simulated.back().x, two.proposals[i].simulated.back().x);
  }
}

}  // namespace
}  // namespace sgdrive
