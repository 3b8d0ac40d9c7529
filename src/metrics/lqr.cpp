#include "metrics/lqr.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "scene/ego_vehicle.h"

namespace sgdrive {
namespace {

// navsim.md §3.4 parameters.
constexpr double kDt = 0.1;
constexpr int kHorizon = 10;
constexpr double kQLongitudinal = 10, kRLongitudinal = 1;
constexpr std::array<double, 3> kQLateral = {1, 10, 0};
constexpr double kRLateral = 1;
constexpr double kJerkPenalty = 1e-4;
constexpr double kCurvatureRatePenalty = 1e-2;
constexpr double kInitialCurvaturePenalty = 1e-10;
constexpr double kStoppingVelocity = 0.2;
constexpr double kStoppingGain = 0.5;

constexpr int kN = LqrTracker::kNumSteps;
using Matrix = std::array<std::array<double, kN>, kN>;
using Vector = std::array<double, kN>;

// Solves M z = b for the symmetric positive definite normal matrices of the two fits (Cholesky
// M = LLᵀ). NAVSIM applies pinv(M); both M are non-singular — the speed fit's A has full column
// rank (row pair k is the first to involve a_{k-1}) and the curvature fit adds a diagonal
// penalty — so pinv(M) = M⁻¹ and the solve agrees with it to float noise. L is built transposed
// in the upper triangle (u[k][i] = L[i][k]) so that the updates run along rows over independent
// entries; each entry still takes its terms in ascending k, so the result is the same to the bit
// as the textbook row-by-row loops.
Vector solve_spd(Matrix u, Vector b) {
  for (int j = 0; j < kN; ++j) {
    for (int k = 0; k < j; ++k)
      for (int i = j; i < kN; ++i) u[j][i] -= u[k][i] * u[k][j];
    require(u[j][j] > 0, "LQR profile fit: reference trajectory gives a singular system");
    u[j][j] = std::sqrt(u[j][j]);
    for (int i = j + 1; i < kN; ++i) u[j][i] /= u[j][j];
  }
  for (int k = 0; k < kN; ++k) {  // L y = b, column by column
    b[k] /= u[k][k];
    for (int i = k + 1; i < kN; ++i) b[i] -= u[k][i] * b[k];
  }
  for (int i = kN - 1; i >= 0; --i) {  // Lᵀ z = y
    for (int k = i + 1; k < kN; ++k) b[i] -= u[i][k] * b[k];
    b[i] /= u[i][i];
  }
  return b;
}

// The design matrix of both fits (§3.4) is an integrator: row r = c_r·(dt, dt², …, dt², 0, …, 0),
// dt² in columns 1..last_r (v_k = v0 + dt·Σ_{j<k} a_j, scaled by c_r).
struct IntegratorRows {
  std::vector<double> scale;  // c_r
  std::vector<int> last;      // last_r, non-decreasing
};

// Least squares ‖A z − y‖² + zᵀ P z through the normal equations (AᵀA + P) z = Aᵀy. Entry (i, j)
// of AᵀA sums only the rows with last_r ≥ max(i, j), and all entries of one column j without a
// penalty share that sum: O(N·rows) instead of O(N²·rows) rank-one updates. Each entry adds the
// same products in the same (row) order as those updates would, so the fit is the same to the bit.
Vector regularised_least_squares(const IntegratorRows& rows, const std::vector<double>& y, const Matrix& penalty) {
  const size_t n = rows.scale.size();
  std::vector<double> first(n), later(n);  // a_r[0] and a_r[j] for 1 ≤ j ≤ last_r
  for (size_t r = 0; r < n; ++r) {
    first[r] = rows.scale[r] * kDt;
    later[r] = rows.scale[r] * (kDt * kDt);
  }
  auto column = [&](int j) -> const std::vector<double>& { return j == 0 ? first : later; };
  // Σ_r a_r[i]·a_r[j] (i ≤ j) added to `start` row by row over the rows with last_r ≥ j (the
  // others add zeros); y in place of column i gives (Aᵀy)_j.
  auto sum = [&](const std::vector<double>& left, int j, double start) {
    const std::vector<double>& right = column(j);
    for (size_t r = std::lower_bound(rows.last.begin(), rows.last.end(), j) - rows.last.begin(); r < n; ++r)
      start += left[r] * right[r];
    return start;
  };
  Matrix m{};
  Vector rhs{};
  for (int j = 0; j < kN; ++j) {
    rhs[j] = sum(y, j, 0.0);
    const double with_first = sum(first, j, 0.0), with_later = sum(later, j, 0.0);
    for (int i = 0; i <= j; ++i) {
      const std::vector<double>& left = column(i);
      if (penalty[i][j] != 0) m[i][j] = sum(left, j, penalty[i][j]);
      else m[i][j] = i == 0 ? with_first : with_later;
      m[j][i] = m[i][j];
    }
  }
  return solve_spd(m, rhs);
}

// v0 (or κ0) followed by its 39 derivatives -> the 40-value profile: x_k = x_0 + dt·Σ_{j<k} ẋ_j.
Vector integrate_profile(const Vector& z) {
  Vector profile{};
  profile[0] = z[0];
  double sum = 0;
  for (int k = 1; k < kN; ++k) {
    sum += z[k];  // numpy cumsum of the derivatives, then scaled by dt
    profile[k] = z[0] + sum * kDt;
  }
  return profile;
}

// NAVSIM's jerk penalty λ·RᵀR (§3.4). R = [0 | D] with D from `_make_banded_difference_matrix(38)`,
// which writes +1 above the diagonal and then −1 over the first 38 columns, erasing every +1 but
// the last row's: D[i][i] = −1 (i < 38), D[37][38] = +1. On the unknowns z = (v0, a_0 … a_38) that
// is λ on the diagonal of z_1 … z_39 and −λ between z_38 and z_39 — a penalty on the accelerations
// themselves, with one true difference at the end. NAVSIM scores with it, so the tracker does too.
Matrix jerk_penalty() {
  Matrix penalty{};
  for (int j = 1; j < kN; ++j) penalty[j][j] = kJerkPenalty;
  penalty[kN - 2][kN - 1] = penalty[kN - 1][kN - 2] = -kJerkPenalty;
  return penalty;
}

// Speed fit (§3.4): d_k ≈ dt·v_k·(cos h_k, sin h_k), rows interleaved x, y, with NAVSIM's "jerk"
// penalty λ‖R z‖².
Vector fit_velocity(const std::vector<EgoState>& p) {
  std::vector<double> y(2 * kN);
  for (int k = 0; k < kN; ++k) {
    y[2 * k] = p[k + 1].x - p[k].x;
    y[2 * k + 1] = p[k + 1].y - p[k].y;
  }
  IntegratorRows rows;
  for (int r = 0; r < 2 * kN; ++r) {
    const int k = r / 2;
    rows.scale.push_back(r % 2 == 0 ? std::cos(p[k].heading) : std::sin(p[k].heading));
    rows.last.push_back(k);
  }
  return integrate_profile(regularised_least_squares(rows, y, jerk_penalty()));
}

// Curvature fit (§3.4): Δh_k ≈ dt·v_k·κ_k; penalties 1e-10 on κ0, 1e-2 on each curvature rate.
Vector fit_curvature(const std::vector<EgoState>& p, const Vector& velocity) {
  std::vector<double> y(kN);
  for (int k = 0; k < kN; ++k) y[k] = principal_value(p[k + 1].heading - p[k].heading);
  IntegratorRows rows;
  for (int k = 0; k < kN; ++k) {
    rows.scale.push_back(velocity[k]);
    rows.last.push_back(k);
  }
  Matrix penalty{};
  penalty[0][0] = kInitialCurvaturePenalty;
  for (int j = 1; j < kN; ++j) penalty[j][j] = kCurvatureRatePenalty;
  return integrate_profile(regularised_least_squares(rows, y, penalty));
}

// Lateral model (e, ψ, δ) composed over the horizon (§3.4 step 3), one-step LQR on its result.
double lateral_steering_rate(const std::array<double, 3>& initial,
                             const std::array<double, kHorizon>& speeds,
                             const std::array<double, kHorizon>& curvatures) {
  using Mat3 = std::array<std::array<double, 3>, 3>;
  Mat3 a = {{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
  std::array<double, 3> b = {0, 0, 0}, g = {0, 0, 0};
  auto apply = [](const Mat3& m, const std::array<double, 3>& v) {
    std::array<double, 3> out{};
    for (int r = 0; r < 3; ++r) out[r] = m[r][0] * v[0] + m[r][1] * v[1] + m[r][2] * v[2];
    return out;
  };
  for (int j = 0; j < kHorizon; ++j) {
    Mat3 step = {{{1, speeds[j] * kDt, 0}, {0, 1, speeds[j] * kDt / ego_vehicle::kWheelBase},
                  {0, 0, 1}}};
    Mat3 next{};
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        next[r][c] = step[r][0] * a[0][c] + step[r][1] * a[1][c] + step[r][2] * a[2][c];
    a = next;
    b = apply(step, b);
    b[2] += kDt;
    g = apply(step, g);
    g[1] += -speeds[j] * curvatures[j] * kDt;
  }
  std::array<double, 3> error = apply(a, initial);
  for (int r = 0; r < 3; ++r) error[r] += g[r];
  error[1] = principal_value(error[1]);
  error[2] = principal_value(error[2]);
  double numerator = 0, denominator = kRLateral;
  for (int r = 0; r < 3; ++r) {
    numerator += b[r] * kQLateral[r] * error[r];
    denominator += b[r] * kQLateral[r] * b[r];
  }
  return -numerator / denominator;
}

}  // namespace

LqrTracker::LqrTracker(const std::vector<EgoState>& reference) : reference_(reference) {
  require(reference.size() == kNumSteps + 1, "LQR tracker needs {} reference states, got {}",
          kNumSteps + 1, reference.size());
  for (size_t k = 0; k < reference.size(); ++k)
    require(std::isfinite(reference[k].x) && std::isfinite(reference[k].y) &&
                std::isfinite(reference[k].heading),
            "LQR reference pose {} is not finite", k);
  velocity_ = fit_velocity(reference);
  curvature_ = fit_curvature(reference, velocity_);
}

TrackerCommand LqrTracker::command(int step, const EgoState& state) const {
  require(step >= 0 && step < kNumSteps, "LQR step {} outside [0, {})", step, kNumSteps);
  // §3.4 step 1: look-ahead reference speed and curvature window padded with κ_r.
  int r = std::min(step + kHorizon, kNumSteps - 1);
  double reference_speed = velocity_[r];
  std::array<double, kHorizon> curvatures;
  for (int j = 0; j < kHorizon; ++j) curvatures[j] = step + j < r ? curvature_[step + j] : curvature_[r];

  // §3.4 step 2: errors against the reference pose at the current step.
  const EgoState& ref = reference_[step];
  double dx = state.x - ref.x, dy = state.y - ref.y;
  double lateral_error = -dx * std::sin(ref.heading) + dy * std::cos(ref.heading);
  double heading_error = principal_value(state.heading - ref.heading);
  double speed = state.vx;

  // §3.4 step 3: the stopping branch, else the one-step longitudinal LQR with B = N·dt.
  if (reference_speed <= kStoppingVelocity && speed <= kStoppingVelocity)
    return {-kStoppingGain * (speed - reference_speed), 0.0};
  constexpr double kB = kHorizon * kDt;
  double acceleration = -(kB * kQLongitudinal * (speed - reference_speed)) /
                        (kB * kQLongitudinal * kB + kRLongitudinal);
  std::array<double, kHorizon> speeds;
  double accel_sum = 0;
  for (int j = 0; j < kHorizon; ++j) {
    speeds[j] = speed + accel_sum * kDt;
    accel_sum += acceleration;
  }
  double steering_rate = lateral_steering_rate({lateral_error, heading_error, state.steering_angle},
                                               speeds, curvatures);
  return {acceleration, steering_rate};
}

}  // namespace sgdrive
