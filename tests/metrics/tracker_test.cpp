// Resampling, LQR tracker and kinematic bicycle of the NAVSIM scorer (docs/reference/navsim.md §3).
#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "metrics/bicycle.h"
#include "metrics/lqr.h"
#include "metrics/resample.h"
#include "metrics/simulate.h"

namespace sgdrive {
namespace {

constexpr int64_t kT0 = 1'600'000'000'000'000;  // a nuPlan-like absolute time stamp (µs)
constexpr double kWheelBase = 3.089;              // docs/reference/navsim.md §3.3

EgoState state_at(double x, double y, double heading, double vx = 0) {
  EgoState s;
  s.x = x;
  s.y = y;
  s.heading = heading;
  s.vx = vx;
  s.time_us = kT0;
  return s;
}

// 8 poses at 0.5 s along the ego's x axis at `speed` m/s.
Trajectory straight(double speed) {
  Trajectory t;
  for (int k = 1; k <= 8; ++k) t.poses.push_back(SE2(speed * 0.5 * k, 0, 0));
  return t;
}

TEST(Resample, StraightAtTenMetresPerSecondInARotatedFrame) {
  // Ego at (100, 50) facing +y: relative x becomes world +y.
  auto states = resample_trajectory(state_at(100, 50, M_PI / 2, 10), kT0, straight(10));
  ASSERT_EQ(states.size(), 41u);
  for (int j = 0; j <= 40; ++j) {
    // Time stamps may be truncated by 1 µs (§3.1), i.e. 1e-5 m at 10 m/s.
    EXPECT_NEAR(states[j].x, 100, 1e-4) << j;
    EXPECT_NEAR(states[j].y, 50 + j, 1e-4) << j;
    EXPECT_NEAR(states[j].heading, M_PI / 2, 1e-9) << j;
    EXPECT_NEAR(static_cast<double>(states[j].time_us - kT0), j * 1e5, 1.0) << j;
  }
}

TEST(Resample, HeadingCrossingPiIsUnwrappedThenWrapped) {
  // World headings 3.0 + 0.1·k cross +π between knots 1 and 2; the interpolated heading at
  // 0.1·j s is 3.0 + 0.02·j, wrapped into [−π, π).
  Trajectory t;
  for (int k = 1; k <= 8; ++k) t.poses.push_back(SE2(k, 0, 0.1 * k));
  auto states = resample_trajectory(state_at(0, 0, 3.0), kT0, t);
  for (int j = 0; j <= 40; ++j) {
    double expected = 3.0 + 0.02 * j;
    if (expected >= M_PI) expected -= 2 * M_PI;
    EXPECT_NEAR(states[j].heading, expected, 1e-6) << j;
    EXPECT_GE(states[j].heading, -M_PI);
    EXPECT_LT(states[j].heading, M_PI);
  }
}

TEST(Resample, ShortHorizonHoldsTheLastPose) {
  Trajectory t;
  t.poses = {SE2(5, 0, 0), SE2(10, 1, 0.2)};  // 1 s horizon
  auto states = resample_trajectory(state_at(0, 0, 0), kT0, t);
  // 0.7 s lies 40 % of the way from the 0.5 s knot to the 1.0 s knot.
  EXPECT_NEAR(states[7].x, 7, 1e-4);
  EXPECT_NEAR(states[7].y, 0.4, 1e-4);
  EXPECT_NEAR(states[7].heading, 0.08, 1e-5);
  for (int j = 10; j <= 40; ++j) {
    EXPECT_NEAR(states[j].x, 10, 1e-9) << j;
    EXPECT_NEAR(states[j].y, 1, 1e-9) << j;
    EXPECT_NEAR(states[j].heading, 0.2, 1e-9) << j;
  }
}

TEST(Resample, RejectsBadInput) {
  Trajectory nan_pose = straight(10);
  nan_pose.poses[3].y = std::nan("");
  EXPECT_THROW(resample_trajectory(state_at(0, 0, 0), kT0, nan_pose), Error);
  EXPECT_THROW(resample_trajectory(state_at(0, 0, 0), kT0, Trajectory{}), Error);
  Trajectory zero_interval = straight(10);
  zero_interval.interval_s = 0;
  EXPECT_THROW(resample_trajectory(state_at(0, 0, 0), kT0, zero_interval), Error);
  EXPECT_THROW(resample_trajectory(state_at(0, 0, std::nan("")), kT0, straight(10)), Error);
}

TEST(Bicycle, OneStepByHand) {
  EgoState s = state_at(1, 2, 0.3, 5);
  s.ax = 0.5;
  s.steering_angle = 0.1;
  s.yaw_rate = 0.2;
  EgoState n = propagate_bicycle(s, {2.0, 0.4}, 0.1);
  // §3.5 by hand: a' = 0.5 + 0.1/0.3·(2 − 0.5) = 1.0; δ_ideal = 0.14;
  // δ_lag = 0.1 + 0.1/0.15·0.04 = 0.1 + 0.08/3; δ̇' = 0.8/3; δ = 0.1 + 0.1·δ̇' = δ_lag.
  double steering_rate = 0.8 / 3;
  double steering = 0.1 + 0.08 / 3;
  EXPECT_NEAR(n.ax, 1.0, 1e-12);
  EXPECT_NEAR(n.steering_rate, steering_rate, 1e-12);
  EXPECT_NEAR(n.x, 1 + 0.5 * std::cos(0.3), 1e-12);
  EXPECT_NEAR(n.y, 2 + 0.5 * std::sin(0.3), 1e-12);
  EXPECT_NEAR(n.heading, 0.3 + 0.5 * std::tan(0.1) / kWheelBase, 1e-12);
  EXPECT_NEAR(n.vx, 5.1, 1e-12);
  EXPECT_EQ(n.vy, 0);
  EXPECT_EQ(n.ay, 0);
  EXPECT_NEAR(n.steering_angle, steering, 1e-12);
  double yaw_rate = 5.1 * std::tan(steering) / kWheelBase;
  EXPECT_NEAR(n.yaw_rate, yaw_rate, 1e-12);
  EXPECT_NEAR(n.yaw_acceleration, (yaw_rate - 0.2) / 0.1, 1e-10);
  EXPECT_EQ(n.time_us, kT0 + 100000);
}

TEST(Bicycle, SteeringIsClippedAtSixtyDegrees) {
  EgoState s = state_at(0, 0, 0, 3);
  s.steering_angle = 1.0;
  // Unclipped: 1 + 0.1·(2/3·1.0/0.1) = 1.667 > π/3.
  EXPECT_DOUBLE_EQ(propagate_bicycle(s, {0, 10}, 0.1).steering_angle, M_PI / 3);
  s.steering_angle = -1.0;
  EXPECT_DOUBLE_EQ(propagate_bicycle(s, {0, -10}, 0.1).steering_angle, -M_PI / 3);
}

TEST(Tracker, StraightReferenceIsTrackedWithinCentimetres) {
  EgoState start = state_at(0, 0, 0, 10);
  auto reference = resample_trajectory(start, kT0, straight(10));
  LqrTracker tracker(reference);
  for (int k = 0; k < LqrTracker::kNumSteps; ++k) {
    EXPECT_NEAR(tracker.velocity_profile()[k], 10, 1e-3) << k;
    EXPECT_NEAR(tracker.curvature_profile()[k], 0, 1e-9) << k;
  }
  auto simulated = simulate_trajectory(start, reference);
  ASSERT_EQ(simulated.size(), 41u);
  for (int j = 0; j <= 40; ++j) {
    EXPECT_NEAR(simulated[j].x, j, 0.03) << j;
    EXPECT_NEAR(simulated[j].y, 0, 1e-9) << j;
    EXPECT_NEAR(simulated[j].vx, 10, 0.01) << j;
  }
}

// The textbook normal equations of §3.4 — A built row by row, AᵀA + P by rank-one updates, a
// Cholesky solve — that the tracker's integrator-structured fit must reproduce to the bit.
namespace dense {
constexpr int kN = LqrTracker::kNumSteps;
constexpr double kDt = 0.1;
using Matrix = std::vector<std::vector<double>>;

std::vector<double> solve(Matrix m, std::vector<double> b) {
  for (int j = 0; j < kN; ++j) {
    for (int k = 0; k < j; ++k) m[j][j] -= m[j][k] * m[j][k];
    m[j][j] = std::sqrt(m[j][j]);
    for (int i = j + 1; i < kN; ++i) {
      for (int k = 0; k < j; ++k) m[i][j] -= m[i][k] * m[j][k];
      m[i][j] /= m[j][j];
    }
  }
  for (int i = 0; i < kN; ++i) {
    for (int k = 0; k < i; ++k) b[i] -= m[i][k] * b[k];
    b[i] /= m[i][i];
  }
  for (int i = kN - 1; i >= 0; --i) {
    for (int k = i + 1; k < kN; ++k) b[i] -= m[k][i] * b[k];
    b[i] /= m[i][i];
  }
  return b;
}

// Row r = scale_r·(dt, dt², …, dt² up to column last_r, 0, …).
std::vector<double> profile(const std::vector<double>& scale, const std::vector<int>& last, const std::vector<double>& y,
                            Matrix m) {
  std::vector<double> rhs(kN, 0);
  for (size_t r = 0; r < y.size(); ++r) {
    std::vector<double> a(kN, 0);
    a[0] = scale[r] * kDt;
    for (int j = 1; j <= last[r]; ++j) a[j] = scale[r] * (kDt * kDt);
    for (int i = 0; i < kN; ++i) {
      rhs[i] += a[i] * y[r];
      for (int j = 0; j < kN; ++j) m[i][j] += a[i] * a[j];
    }
  }
  const std::vector<double> z = solve(m, rhs);
  std::vector<double> out(kN);
  double sum = 0;
  out[0] = z[0];
  for (int k = 1; k < kN; ++k) out[k] = z[0] + (sum += z[k]) * kDt;
  return out;
}

// NAVSIM's jerk penalty (§3.4), built as its numpy code builds it: D = zeros(38, 39); D[:, 1:] = I;
// D[:, :-1] = −I (which overwrites all but the last row's +1); R = [0 | D]; 1e-4·RᵀR.
Matrix navsim_jerk_penalty() {
  const int rows = kN - 2;
  Matrix d(rows, std::vector<double>(rows + 1, 0));
  for (int i = 0; i < rows; ++i) d[i][i + 1] = 1;
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < rows; ++j) d[i][j] = i == j ? -1 : 0;
  Matrix penalty(kN, std::vector<double>(kN, 0));
  for (int i = 0; i < kN; ++i)
    for (int j = 0; j < kN; ++j) {
      double sum = 0;
      for (int r = 0; r < rows; ++r) sum += (i > 0 ? d[r][i - 1] : 0) * (j > 0 ? d[r][j - 1] : 0);
      penalty[i][j] = 1e-4 * sum;
    }
  return penalty;
}
}  // namespace dense

TEST(Tracker, NavsimJerkPenaltyIsNotADifferenceMatrix) {
  // Written out (§3.4): λ on the diagonal of a_0 … a_38 (unknowns 1 … 39), −λ between a_37 and
  // a_38 only, nothing on v0 and no other off-diagonal entry.
  const dense::Matrix p = dense::navsim_jerk_penalty();
  for (int i = 0; i < dense::kN; ++i)
    for (int j = 0; j < dense::kN; ++j) {
      double expected = i == j && i > 0 ? 1e-4 : 0;
      if ((i == 38 && j == 39) || (i == 39 && j == 38)) expected = -1e-4;
      EXPECT_EQ(p[i][j], expected) << i << ", " << j;
    }
}

TEST(Tracker, ProfilesEqualTheDenseNormalEquations) {
  // An S-bend with a speed change, at UTM-like coordinates.
  std::vector<EgoState> reference;
  for (int k = 0; k <= 40; ++k) {
    double t = 0.1 * k;
    reference.push_back(state_at(664000 + 8 * t + 0.4 * t * t, 3997000 + 3 * std::sin(t), 0.3 * std::cos(t)));
  }
  const LqrTracker tracker(reference);
  using dense::kN;
  std::vector<double> scale, y;
  std::vector<int> last;
  for (int r = 0; r < 2 * kN; ++r) {
    const int k = r / 2;
    scale.push_back(r % 2 == 0 ? std::cos(reference[k].heading) : std::sin(reference[k].heading));
    last.push_back(k);
    y.push_back(r % 2 == 0 ? reference[k + 1].x - reference[k].x : reference[k + 1].y - reference[k].y);
  }
  const std::vector<double> velocity = dense::profile(scale, last, y, dense::navsim_jerk_penalty());
  // The penalty nuPlan intended (a true first difference) fits another profile: the comparison
  // below tells the two apart.
  dense::Matrix difference(kN, std::vector<double>(kN, 0));
  for (int j = 1; j + 1 < kN; ++j) {
    difference[j][j] += 1e-4, difference[j + 1][j + 1] += 1e-4;
    difference[j][j + 1] -= 1e-4, difference[j + 1][j] -= 1e-4;
  }
  const std::vector<double> intended = dense::profile(scale, last, y, difference);
  double gap = 0;
  for (int k = 0; k < kN; ++k) gap = std::max(gap, std::abs(intended[k] - velocity[k]));
  EXPECT_GT(gap, 1e-4);
  std::vector<double> speeds(velocity), heading_steps;
  std::vector<int> steps;
  for (int k = 0; k < kN; ++k) {
    heading_steps.push_back(principal_value(reference[k + 1].heading - reference[k].heading));
    steps.push_back(k);
  }
  dense::Matrix rates(kN, std::vector<double>(kN, 0));
  rates[0][0] = 1e-10;
  for (int j = 1; j < kN; ++j) rates[j][j] = 1e-2;
  const std::vector<double> curvature = dense::profile(speeds, steps, heading_steps, rates);
  // The tracker solves the same least squares in the profile values (a band, not a dense
  // matrix): the same minimiser up to rounding.
  for (int k = 0; k < kN; ++k) {
    EXPECT_NEAR(tracker.velocity_profile()[k], velocity[k], 1e-9) << k;
    EXPECT_NEAR(tracker.curvature_profile()[k], curvature[k], 1e-9) << k;
  }
  // Not a degenerate fit: |d/dt (x, y)| = |(8, 3)| ≈ 8.5 m/s at the start, mostly along the heading.
  EXPECT_GT(tracker.velocity_profile()[0], 7.5);
  EXPECT_LT(tracker.velocity_profile()[0], 9.5);
}

TEST(Tracker, LongitudinalLawByHand) {
  auto reference = resample_trajectory(state_at(0, 0, 0, 10), kT0, straight(10));
  LqrTracker tracker(reference);
  // On the reference pose at 8 m/s: accel = −(B q Δv)/(B q B + r) with B = 1, q = 10, r = 1.
  TrackerCommand c = tracker.command(0, state_at(0, 0, 0, 8));
  EXPECT_NEAR(c.acceleration, 10.0 / 11 * 2, 1e-4);
  EXPECT_NEAR(c.steering_rate, 0, 1e-9);
}

TEST(Tracker, LateralLawByHand) {
  auto reference = resample_trajectory(state_at(0, 0, 0, 10), kT0, straight(10));
  LqrTracker tracker(reference);
  // 0.5 m left of the straight reference at the reference speed: accel ≈ 0, so v_j = 10. Composing
  // B ← M_j B + (0, 0, dt) ten times gives B2 = N·dt, B1 = v·dt²·Σj / L, B0 = v²·dt³·Σ j(j−1)/2 / L;
  // err = (e, 0, 0) and steering rate = −B0·q_e·e / (B0²·q_e + B1²·q_ψ + R) (§3.4).
  const double v = 10, dt = 0.1, e = 0.5;
  double b1 = v * dt * dt * 45 / kWheelBase;
  double b0 = v * v * dt * dt * dt * 120 / kWheelBase;
  TrackerCommand c = tracker.command(0, state_at(0, e, 0, v));
  EXPECT_NEAR(c.acceleration, 0, 1e-3);
  EXPECT_NEAR(c.steering_rate, -b0 * e / (b0 * b0 + 10 * b1 * b1 + 1), 1e-4);
}

TEST(Tracker, ConstantCurvatureGivesYawRateSpeedOverRadius) {
  const double radius = 20, speed = 8;
  std::vector<EgoState> reference;
  for (int j = 0; j <= 40; ++j) {
    double angle = speed * 0.1 * j / radius;
    EgoState s = state_at(radius * std::sin(angle), radius * (1 - std::cos(angle)), angle);
    s.time_us = kT0 + j * 100000;
    reference.push_back(s);
  }
  LqrTracker tracker(reference);
  for (int k = 0; k < LqrTracker::kNumSteps; ++k)
    EXPECT_NEAR(tracker.curvature_profile()[k], 1 / radius, 1e-3) << k;
  // The ego enters the curve already steering for it: tan δ = L/R.
  EgoState start = state_at(0, 0, 0, speed);
  start.steering_angle = std::atan(kWheelBase / radius);
  auto simulated = simulate_trajectory(start, reference);
  // State 0 is the start, whose yaw rate is 0 by §3.2.
  for (int j = 1; j <= 40; ++j) EXPECT_NEAR(simulated[j].yaw_rate, speed / radius, 0.02) << j;
  EXPECT_NEAR(std::hypot(simulated[40].x, simulated[40].y - radius), radius, 0.3);
}

TEST(Tracker, StopReferenceKeepsAStoppedEgoStopped) {
  EgoState start = state_at(3, 4, 1);
  std::vector<EgoState> reference(41, start);
  auto simulated = simulate_trajectory(start, reference);
  for (const EgoState& s : simulated) {
    EXPECT_EQ(s.x, 3);
    EXPECT_EQ(s.y, 4);
    EXPECT_EQ(s.heading, 1);
    EXPECT_EQ(s.vx, 0);
    EXPECT_EQ(s.steering_angle, 0);
  }
  // A creeping ego takes the stopping branch: accel = −0.5·(0.1 − 0), no steering.
  TrackerCommand c = LqrTracker(reference).command(0, state_at(3, 4, 1, 0.1));
  EXPECT_NEAR(c.acceleration, -0.05, 1e-12);
  EXPECT_EQ(c.steering_rate, 0);
}

TEST(Tracker, RejectsBadReferences) {
  EgoState start = state_at(0, 0, 0, 10);
  auto reference = resample_trajectory(start, kT0, straight(10));
  std::vector<EgoState> short_reference(reference.begin(), reference.end() - 1);
  EXPECT_THROW(simulate_trajectory(start, short_reference), Error);
  reference[5].x = std::nan("");
  EXPECT_THROW(simulate_trajectory(start, reference), Error);
}

TEST(Simulate, BatchMatchesOneByOneWhateverTheThreads) {
  EgoState start = state_at(10, -5, 0.4, 6);
  std::vector<std::vector<EgoState>> references;
  for (int p = 0; p < 6; ++p) {
    Trajectory t;
    for (int k = 1; k <= 8; ++k) t.poses.push_back(SE2(3.0 * k, 0.1 * p * k, 0.05 * p * k));
    references.push_back(resample_trajectory(start, kT0, t));
  }
  auto batch = simulate_trajectories(start, references, 2);
  ASSERT_EQ(batch.size(), references.size());
  for (size_t p = 0; p < references.size(); ++p) {
    auto single = simulate_trajectory(start, references[p]);
    for (int j = 0; j <= 40; ++j) {
      EXPECT_EQ(batch[p][j].x, single[j].x);
      EXPECT_EQ(batch[p][j].heading, single[j].heading);
    }
  }
}

}  // namespace
}  // namespace sgdrive
