#include "metrics/progress.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "metrics/pdm_score.h"

namespace sgdrive {
namespace {

EgoState at(double x, double y, double heading) {
  EgoState s;
  s.x = x, s.y = y, s.heading = heading;
  return s;
}

const Polyline kStraight({{-100, 0}, {0, 0}, {200, 0}});

TEST(RawProgress, ArcLengthGainOfTheBoxCentre) {
  // Same heading: the 1.461 m centre offset cancels; the lateral offset does not count.
  EXPECT_NEAR(raw_progress({at(0, 0, 0), at(4, 1, 0), at(8, 2, 0)}, kStraight), 8.0, 1e-12);
  // Start facing backwards (centre at x = −1.461), end facing left (centre at x = 8).
  EXPECT_NEAR(raw_progress({at(0, 0, M_PI), at(8, 0, M_PI / 2)}, kStraight), 8 + 1.461, 1e-12);
}

TEST(RawProgress, NeverNegative) {
  EXPECT_EQ(raw_progress({at(10, 0, 0), at(2, 0, 0)}, kStraight), 0.0);
}

TEST(RawProgress, RejectsBadInput) {
  EXPECT_THROW(raw_progress({}, kStraight), Error);
  EXPECT_THROW(raw_progress({at(0, 0, 0)}, Polyline({{0, 0}})), Error);
  EXPECT_THROW(raw_progress({at(NAN, 0, 0)}, kStraight), Error);
}

TEST(EgoProgress, RatioToTheBestProposal) {
  EXPECT_DOUBLE_EQ(ego_progress_score(8, 10, 1), 0.8);
  EXPECT_DOUBLE_EQ(ego_progress_score(12, 10, 1), 1.0);  // out-progressing PDM-Closed
}

TEST(EgoProgress, SmallProgressIsNotCompared) {
  EXPECT_EQ(ego_progress_score(1, 4, 1), 1.0);
  EXPECT_EQ(ego_progress_score(0, 5.0, 0.5), 1.0);  // 5 m is not above the threshold
  EXPECT_EQ(ego_progress_score(0, 4, 0), 0.0);
}

TEST(EgoProgress, MaskedByNoCollisionAndDrivableArea) {
  EXPECT_DOUBLE_EQ(masked_progress(8, 0.5, 1), 4.0);
  EXPECT_DOUBLE_EQ(masked_progress(8, 1, 0), 0.0);
  // A static-object collision (NC = 0.5) halves the agent's EP against a 10 m reference.
  EXPECT_DOUBLE_EQ(ego_progress_score(masked_progress(10, 0.5, 1), 10, 0.5), 0.5);
  // The reference is masked too: a colliding PDM-Closed proposal counts for nothing.
  EXPECT_DOUBLE_EQ(ego_progress_score(8, masked_progress(20, 0, 1), 1), 1.0);
  EXPECT_THROW(ego_progress_score(-1, 10, 1), Error);
}

TEST(PdmScore, WeightedAverageTimesMultipliers) {
  PdmSubScores s{1, 1, 0, 1, 0.8, 0};
  EXPECT_DOUBLE_EQ(pdm_score(s), (5 * 0.8 + 5) / 12.0);  // 0.75
  s.driving_direction = 1;                                // weight 0 in v1.1
  EXPECT_DOUBLE_EQ(pdm_score(s), 0.75);
  EXPECT_DOUBLE_EQ(pdm_score({0.5, 1, 0, 1, 1, 1}), 0.5);
  EXPECT_DOUBLE_EQ(pdm_score({1, 0, 1, 1, 1, 1}), 0.0);
  EXPECT_DOUBLE_EQ(pdm_score({1, 1, 1, 0, 0.5, 1}), (2.5 + 2) / 12.0);
  // The RL reward's train-time weights (docs/reference/sgdrive.md §9.4): EP 10, TTC 5, C 2.
  EXPECT_DOUBLE_EQ(pdm_score({0.5, 1, 1, 1, 0.8, 0}, {10, 5, 2}), 0.5 * (8 + 5) / 17.0);
  EXPECT_THROW(pdm_score({1.5, 1, 1, 1, 1, 1}), Error);
  EXPECT_THROW(pdm_score({1, 1, 1, 1, NAN, 1}), Error);
}

TEST(PdmScore, MeanOverScenes) {
  EXPECT_DOUBLE_EQ(mean_score({0.75, 0.5, 0.0}), 1.25 / 3);
  EXPECT_THROW(mean_score({}), Error);
}

}  // namespace
}  // namespace sgdrive
