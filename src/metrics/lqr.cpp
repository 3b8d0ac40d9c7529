#include "metrics/lqr.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "scene/ego_vehicle.h"

namespace sgdrive {
namespace {

// docs/reference/navsim.md §3.4 parameters.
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
using Vector = std::array<double, kN>;

// The normal equations of both profile fits, written in the profile values x_0 … x_39 instead of
// NAVSIM's unknowns (x_0 and the 39 derivatives, x_k = x_0 + dt·Σ_{j<k} ẋ_j): the map between the
// two is invertible, so the minimiser is the same, and in x the data term is diagonal and the
// derivative penalties are differences — a symmetric positive definite band of half-width 2,
// solved by banded Cholesky in O(N) where NAVSIM forms a dense 40 × 40 pseudo-inverse. The
// profiles agree with NAVSIM's to ~1e-12 (docs/experiments.md, "Scorer against NAVSIM's code").
class BandedSystem {
 public:
  static constexpr int kBand = 2;
  void add(int i, int j, double value) { band_[std::min(i, j)][std::abs(i - j)] += value; }
  void add_rhs(int i, double value) { rhs_[i] += value; }
  // λ·(Σ_k c_k x_k)² over consecutive unknowns starting at `first`.
  template <size_t K>
  void add_penalty(int first, const std::array<double, K>& c, double lambda) {
    for (size_t a = 0; a < K; ++a)
      for (size_t b = a; b < K; ++b) add(first + int(a), first + int(b), lambda * c[a] * c[b]);
  }

  Vector solve() const {
    std::array<std::array<double, kBand + 1>, kN> l{};  // l[i][d] = L[i][i − d]
    for (int i = 0; i < kN; ++i)
      for (int d = std::min(i, kBand); d >= 0; --d) {
        const int j = i - d;
        double sum = band_[j][d];
        for (int k = std::max(0, i - kBand); k < j; ++k) sum -= l[i][i - k] * l[j][j - k];
        if (d > 0) {
          l[i][d] = sum / l[j][0];
        } else {
          require(sum > 0, "LQR profile fit: reference trajectory gives a singular system");
          l[i][0] = std::sqrt(sum);
        }
      }
    Vector x = rhs_;
    for (int i = 0; i < kN; ++i) {  // L y = b
      for (int k = std::max(0, i - kBand); k < i; ++k) x[i] -= l[i][i - k] * x[k];
      x[i] /= l[i][0];
    }
    for (int i = kN - 1; i >= 0; --i) {  // Lᵀ x = y
      for (int k = i + 1; k <= std::min(kN - 1, i + kBand); ++k) x[i] -= l[k][k - i] * x[k];
      x[i] /= l[i][0];
    }
    return x;
  }

 private:
  std::array<std::array<double, kBand + 1>, kN> band_{};  // band_[i][d] = M[i][i + d]
  Vector rhs_{};
};

// Speed fit (§3.4): d_k ≈ dt·v_k·(cos h_k, sin h_k) in least squares, plus NAVSIM's "jerk"
// penalty λ‖R z‖². R = [0 | D] with D from `_make_banded_difference_matrix(38)`, which writes +1
// above the diagonal and then −1 over the first 38 columns, erasing every +1 but the last row's:
// the penalty is λ(Σ_{j ≤ 36} a_j² + (a_38 − a_37)²) — the accelerations' size, with one true
// difference at the end — not nuPlan's intended Σ (a_{j+1} − a_j)². NAVSIM scores with it, so the
// tracker does too. In the speeds, a_j = (v_{j+1} − v_j)/dt.
Vector fit_velocity(const std::vector<EgoState>& p) {
  BandedSystem system;
  for (int k = 0; k < kN; ++k) {
    const double c = std::cos(p[k].heading), s = std::sin(p[k].heading);
    system.add(k, k, kDt * kDt * (c * c + s * s));
    system.add_rhs(k, kDt * (c * (p[k + 1].x - p[k].x) + s * (p[k + 1].y - p[k].y)));
  }
  const double lambda = kJerkPenalty / (kDt * kDt);
  for (int j = 0; j + 3 < kN; ++j) system.add_penalty(j, std::array<double, 2>{-1, 1}, lambda);  // a_0 … a_36
  system.add_penalty(kN - 3, std::array<double, 3>{1, -2, 1}, lambda);                          // a_38 − a_37
  return system.solve();
}

// Curvature fit (§3.4): Δh_k ≈ dt·v_k·κ_k; penalties 1e-10 on κ_0 and 1e-2 on each curvature
// rate κ̇_j = (κ_{j+1} − κ_j)/dt.
Vector fit_curvature(const std::vector<EgoState>& p, const Vector& velocity) {
  BandedSystem system;
  for (int k = 0; k < kN; ++k) {
    system.add(k, k, kDt * kDt * velocity[k] * velocity[k]);
    system.add_rhs(k, kDt * velocity[k] * principal_value(p[k + 1].heading - p[k].heading));
  }
  system.add(0, 0, kInitialCurvaturePenalty);
  for (int j = 0; j + 1 < kN; ++j)
    system.add_penalty(j, std::array<double, 2>{-1, 1}, kCurvatureRatePenalty / (kDt * kDt));
  return system.solve();
}

// Lateral model (e, ψ, δ) composed over the horizon (§3.4 step 3), one-step LQR on its result.
// Each step matrix is I + [[0, v dt, 0], [0, 0, v dt / L], [0, 0, 0]], so the composed A stays
// upper unitriangular and only its entries a01, a02, a12 move; the updates below are NAVSIM's
// dense 3 × 3 products with their exact zero and unit terms left out.
double lateral_steering_rate(const std::array<double, 3>& initial,
                             const std::array<double, kHorizon>& speeds,
                             const std::array<double, kHorizon>& curvatures) {
  double a01 = 0, a02 = 0, a12 = 0;
  std::array<double, 3> b = {0, 0, 0}, g = {0, 0, 0};
  for (int j = 0; j < kHorizon; ++j) {
    const double m01 = speeds[j] * kDt, m12 = speeds[j] * kDt / ego_vehicle::kWheelBase;
    a02 += m01 * a12;  // A ← M A (a02 takes the old a12)
    a01 += m01;
    a12 += m12;
    b = {b[0] + m01 * b[1], b[1] + m12 * b[2], b[2] + kDt};  // B ← M B + (0, 0, dt)
    g = {g[0] + m01 * g[1], g[1] + m12 * g[2] - speeds[j] * curvatures[j] * kDt, g[2]};  // g ← M g + g_j
  }
  const auto [e, psi, delta] = initial;
  std::array<double, 3> error = {e + a01 * psi + a02 * delta + g[0], psi + a12 * delta + g[1], delta + g[2]};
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
