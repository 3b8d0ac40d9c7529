#include "metrics/scorer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "common/error.h"
#include "pdm_test_road.h"

namespace sgdrive {
namespace {

using pdm_test::object;
using pdm_test::straight;

MetricCache cruising_cache(const std::vector<WorldObject>& objects = {}) {
  return pdm_test::cruising_cache("cruise", objects);
}

// PDM-Closed's 51 reference states at `speed` along the lane, stamped from the cache's t0.
std::vector<EgoState> reference_at(const MetricCache& cache, double speed) {
  std::vector<EgoState> states(51);
  for (int i = 0; i < 51; ++i) {
    states[i].x = speed * 0.1 * i;
    states[i].y = -2;
    states[i].time_us = cache.timestamp_us + i * 100'000;
  }
  return states;
}

double formula(const PdmSubScores& s) {  // docs/reference/navsim.md §5 Aggregate, written out
  return s.no_collision * s.drivable_area * (5 * s.ego_progress + 5 * s.time_to_collision + 2 * s.comfort) / 12;
}

TEST(Scorer, CollisionFreeHumanOnItsLaneScoresOne) {
  PdmResult r = score_proposals(cruising_cache(), {straight(10)});
  ASSERT_EQ(r.proposals.size(), 1u);
  EXPECT_EQ(r.token, "cruise");
  EXPECT_FALSE(r.reference_available);
  const PdmSubScores& s = r.proposals[0].sub;
  EXPECT_EQ(s.no_collision, 1);
  EXPECT_EQ(s.drivable_area, 1);
  EXPECT_EQ(s.driving_direction, 1);
  EXPECT_EQ(s.time_to_collision, 1);
  EXPECT_EQ(s.comfort, 1);
  EXPECT_EQ(s.ego_progress, 1);  // no reference: the ≤ 5 m branch, NC·DAC ≠ 0
  EXPECT_DOUBLE_EQ(r.proposals[0].score, 1);
}

TEST(Scorer, ParkedCarAheadIsAnAtFaultCollision) {
  // A vehicle standing on the lane 30 m ahead: STOPPED_TRACK, at fault, NC = 0, so PDMS = 0 and
  // EP (no reference) = 0 since NC·DAC = 0.
  PdmResult r = score_proposals(cruising_cache({object("parked", AgentClass::vehicle, {30, -2})}), {straight(10)});
  EXPECT_EQ(r.proposals[0].sub.no_collision, 0);
  EXPECT_EQ(r.proposals[0].sub.drivable_area, 1);
  EXPECT_EQ(r.proposals[0].sub.ego_progress, 0);
  EXPECT_EQ(r.proposals[0].score, 0);
}

TEST(Scorer, ProgressIsNormalisedByThePdmClosedReference) {
  MetricCache cache = cruising_cache();
  cache.reference_trajectory = reference_at(cache, 10);
  PdmResult r = score_proposals(cache, {straight(10), straight(5), straight(12)});
  ASSERT_TRUE(r.reference_available);
  ASSERT_EQ(r.proposals.size(), 3u);
  // The reference against itself: EP = 1.
  EXPECT_DOUBLE_EQ(r.reference.sub.ego_progress, 1);
  // The agent that matches the reference (straight(10) resampled = the reference resampled) ties.
  EXPECT_NEAR(r.proposals[0].sub.ego_progress, 1, 1e-9);
  // Half the speed target: the tracker brakes from 10 m/s, so the centre covers well under the
  // reference's ~40 m but more than half of it.
  EXPECT_GT(r.proposals[1].sub.ego_progress, 0.5);
  EXPECT_LT(r.proposals[1].sub.ego_progress, 0.95);
  // Out-progressing PDM-Closed gives exactly 1 (§5 EP).
  EXPECT_EQ(r.proposals[2].sub.ego_progress, 1);
  for (const auto& p : r.proposals) EXPECT_NEAR(p.score, formula(p.sub), 1e-12);
}

TEST(Scorer, EachProposalScoresAsIfAloneAndThreadsDoNotMatter) {
  MetricCache cache = cruising_cache({object("lead", AgentClass::vehicle, {60, -2}, {0.5, 0})});
  cache.reference_trajectory = reference_at(cache, 9);
  std::vector<Trajectory> batch;
  for (int i = 0; i < 8; ++i) batch.push_back(straight(4 + 2 * i));
  PdmResult one = score_proposals(cache, batch, 1);
  PdmResult two = score_proposals(cache, batch, 2);
  ASSERT_EQ(one.proposals.size(), 8u);
  bool some_collide = false, some_clear = false;
  for (size_t i = 0; i < batch.size(); ++i) {
    EXPECT_EQ(one.proposals[i].score, two.proposals[i].score);
    EXPECT_EQ(one.proposals[i].sub.ego_progress, two.proposals[i].sub.ego_progress);
    PdmResult alone = score_proposals(cache, {batch[i]});
    EXPECT_EQ(alone.proposals[0].score, one.proposals[i].score);
    some_collide |= one.proposals[i].sub.no_collision == 0;
    some_clear |= one.proposals[i].sub.no_collision == 1;
  }
  // The lead car (60 m ahead at 5 m/s) is reached only by the fast proposals: the batch is mixed.
  EXPECT_TRUE(some_collide);
  EXPECT_TRUE(some_clear);
}

void expect_error_naming_scene(const Trajectory& t, const std::string& what) {
  try {
    score_proposals(cruising_cache(), {straight(10), t});
    FAIL() << "accepted a trajectory with " << what;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cruise"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

TEST(Scorer, BadTrajectoriesAreErrorsNamingTheScene) {
  Trajectory nan = straight(10);
  nan.poses[3].y = std::numeric_limits<double>::quiet_NaN();
  expect_error_naming_scene(nan, "not finite");
  Trajectory inf_heading = straight(10);
  inf_heading.poses[7].heading = std::numeric_limits<double>::infinity();
  expect_error_naming_scene(inf_heading, "not finite");
  Trajectory short_one = straight(10);
  short_one.poses.pop_back();
  expect_error_naming_scene(short_one, "7 poses");
  Trajectory far = straight(10);
  far.poses[5].x = 2e6;
  expect_error_naming_scene(far, "m from the ego");
  Trajectory slow_sampling = straight(10);
  slow_sampling.interval_s = 0.1;
  expect_error_naming_scene(slow_sampling, "interval");
}

TEST(Scorer, AnAbsurdButFiniteTrajectoryIsScoredAsNavsimScoresIt) {
  // 700 m ahead in 4 s: NAVSIM simulates and scores it; the tracked ego leaves the road (which ends
  // at x = 230) and fails DAC.
  MetricCache cache = cruising_cache();
  cache.reference_trajectory = reference_at(cache, 10);
  const PdmResult result = score_proposals(cache, {straight(175)});
  EXPECT_EQ(result.proposals.at(0).sub.drivable_area, 0);
  EXPECT_EQ(result.proposals.at(0).score, 0);
}

TEST(Scorer, BrokenCacheIsAnErrorNamingTheScene) {
  MetricCache cache = cruising_cache();
  cache.centerline = DiscretePath();  // no route
  try {
    score_proposals(cache, {straight(10)});
    FAIL() << "scored without a centerline";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("scene cruise"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace sgdrive
