#include "metrics/resample.h"

#include <algorithm>

#include "common/error.h"

namespace sgdrive {
namespace {

// NAVSIM's time stamps: int((offset_s + t0_s)·1e6) with t0_s = t0_us·1e-6 (docs/reference/navsim.md §3.1 step 2);
// Python's int() truncates toward zero, as the cast does.
int64_t offset_time_us(double offset_s, int64_t t0_us) {
  return static_cast<int64_t>((offset_s + static_cast<double>(t0_us) * 1e-6) * 1e6);
}

// numpy.unwrap: remove jumps larger than π between consecutive angles.
std::vector<double> unwrap(const std::vector<double>& angles) {
  std::vector<double> out(angles);
  double correction = 0;
  for (size_t k = 1; k < angles.size(); ++k) {
    double step = angles[k] - angles[k - 1];
    double step_mod = principal_value(step);
    if (step_mod == -M_PI && step > 0) step_mod = M_PI;
    if (std::abs(step) >= M_PI) correction += step_mod - step;
    out[k] = angles[k] + correction;
  }
  return out;
}

// scipy interp1d (linear) between knots lo and lo + 1.
double lerp(double t, double t_lo, double t_hi, double y_lo, double y_hi) {
  double slope = (y_hi - y_lo) / (t_hi - t_lo);
  return slope * (t - t_lo) + y_lo;
}

bool is_finite(const EgoState& s) {
  for (double v : {s.x, s.y, s.heading, s.vx, s.vy, s.ax, s.ay, s.steering_angle, s.steering_rate,
                   s.yaw_rate, s.yaw_acceleration})
    if (!std::isfinite(v)) return false;
  return true;
}

}  // namespace

std::vector<EgoState> interpolate_states_at(const std::vector<EgoState>& knots, const std::vector<int64_t>& times_us) {
  require(knots.size() >= 2, "trajectory interpolation needs at least 2 states, got {}",
          knots.size());
  std::vector<double> times, headings;
  for (size_t k = 0; k < knots.size(); ++k) {
    require(is_finite(knots[k]), "trajectory state {} is not finite", k);
    require(k == 0 || knots[k].time_us > knots[k - 1].time_us,
            "trajectory state {} is not later than the one before", k);
    times.push_back(static_cast<double>(knots[k].time_us));
    headings.push_back(knots[k].heading);
  }
  std::vector<double> unwrapped = unwrap(headings);

  std::vector<EgoState> samples(times_us.size());
  for (size_t j = 0; j < times_us.size(); ++j) {
    int64_t t_us = std::clamp(times_us[j], knots.front().time_us, knots.back().time_us);
    double t = static_cast<double>(t_us);
    // scipy's searchsorted(side="left") clipped to [1, n-1]: an exact knot time takes the segment
    // ending at that knot.
    size_t hi = std::lower_bound(times.begin(), times.end(), t) - times.begin();
    hi = std::clamp<size_t>(hi, 1, knots.size() - 1);
    size_t lo = hi - 1;
    const EgoState &a = knots[lo], &b = knots[hi];
    auto at = [&](double ya, double yb) { return lerp(t, times[lo], times[hi], ya, yb); };
    EgoState& s = samples[j];
    s.x = at(a.x, b.x);
    s.y = at(a.y, b.y);
    s.heading = principal_value(at(unwrapped[lo], unwrapped[hi]));
    s.vx = at(a.vx, b.vx);
    s.vy = at(a.vy, b.vy);
    s.ax = at(a.ax, b.ax);
    s.ay = at(a.ay, b.ay);
    s.steering_angle = at(a.steering_angle, b.steering_angle);
    s.time_us = t_us;
  }
  return samples;
}

std::vector<EgoState> interpolate_states(const std::vector<EgoState>& knots, int64_t t0_us) {
  std::vector<int64_t> times_us;
  for (int j = 0; j < kNumSimulationStates; ++j) times_us.push_back(offset_time_us(j * kSimulationInterval_s, t0_us));
  return interpolate_states_at(knots, times_us);
}

std::vector<EgoState> resample_trajectory(const EgoState& current, int64_t t0_us,
                                          const Trajectory& trajectory) {
  require(!trajectory.poses.empty(), "trajectory has no poses");
  require(std::isfinite(trajectory.interval_s) && trajectory.interval_s > 0,
          "trajectory interval must be positive, got {}", trajectory.interval_s);
  require(is_finite(current), "current ego state is not finite");

  std::vector<EgoState> knots{current};
  knots.front().time_us = t0_us;
  double c = std::cos(current.heading), s = std::sin(current.heading);
  for (size_t k = 0; k < trajectory.poses.size(); ++k) {
    const SE2& p = trajectory.poses[k];
    require(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.heading),
            "trajectory pose {} is not finite ({}, {}, {})", k, p.x, p.y, p.heading);
    // Relative -> world pose (§3.1 step 1); the new knot has zero velocity, acceleration, steering.
    EgoState knot;
    knot.x = current.x + c * p.x - s * p.y;
    knot.y = current.y + s * p.x + c * p.y;
    knot.heading = wrap_angle(current.heading + p.heading);
    knot.time_us = offset_time_us((k + 1) * trajectory.interval_s, t0_us);
    knots.push_back(knot);
  }
  return interpolate_states(knots, t0_us);
}

}  // namespace sgdrive
