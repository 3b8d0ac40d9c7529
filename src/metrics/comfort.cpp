#include "metrics/comfort.h"

#include <cmath>

#include "common/error.h"
#include "metrics/savgol.h"

namespace sgdrive {
namespace {

constexpr double kStep = 0.1;  // s between simulated states (§5 C)

// Bounds of the §5 C table (NAVSIM's pdm_comfort_metrics).
constexpr double kMinLonAcceleration = -4.05, kMaxLonAcceleration = 2.40;
constexpr double kMaxAbsLatAcceleration = 4.89;
constexpr double kMaxAbsJerkMagnitude = 8.37;
constexpr double kMaxAbsLonJerk = 4.13;
constexpr double kMaxAbsYawAcceleration = 1.93;
constexpr double kMaxAbsYawRate = 0.95;

// Windows of the §5 C table; savgol_filter clips each to the number of states.
constexpr int kAccelerationWindow = 41;       // lon./lat. acceleration checks
constexpr int kJerkAccelerationWindow = 8;    // the acceleration that the jerk differentiates
constexpr int kJerkWindow = 41;
constexpr int kYawWindow = 5;

std::vector<double> rounded(std::vector<double> series) {
  for (double& v : series) v = round8(v);
  return series;
}

// lo < v < hi at every sample: NAVSIM's bounds are strict.
bool within(const std::vector<double>& series, double lo, double hi) {
  for (double v : series)
    if (!(lo < v && v < hi)) return false;
  return true;
}

std::vector<double> jerk(const std::vector<double>& acceleration) {
  const std::vector<double> smoothed =
      rounded(savgol_filter(acceleration, kJerkAccelerationWindow, 2));
  return rounded(savgol_filter(smoothed, kJerkWindow, 2, 1, kStep));
}

}  // namespace

double round8(double x) { return std::nearbyint(x * 1e8) / 1e8; }

std::vector<double> unwrap_headings(const std::vector<double>& headings) {
  constexpr double kTwoPi = 2 * M_PI;
  std::vector<double> unwrapped(headings.size());
  double turns = 0;
  for (size_t i = 0; i < headings.size(); ++i) {
    if (i > 0) turns += std::nearbyint((headings[i] - headings[i - 1]) / kTwoPi);
    unwrapped[i] = headings[i] - kTwoPi * turns;
  }
  return unwrapped;
}

ComfortChecks comfort_checks(const std::vector<EgoState>& states) {
  require(states.size() >= 2, "comfort: need at least 2 states, got {}", states.size());
  std::vector<double> ax, ay, magnitude, heading;
  for (size_t i = 0; i < states.size(); ++i) {
    const EgoState& s = states[i];
    require(std::isfinite(s.ax) && std::isfinite(s.ay) && std::isfinite(s.heading),
            "comfort: state {} has a non-finite acceleration or heading", i);
    ax.push_back(s.ax);
    ay.push_back(s.ay);
    magnitude.push_back(std::hypot(s.ax, s.ay));
    heading.push_back(s.heading);
  }
  heading = unwrap_headings(heading);

  ComfortChecks c;
  c.lon_acceleration = within(rounded(savgol_filter(ax, kAccelerationWindow, 2)),
                              kMinLonAcceleration, kMaxLonAcceleration);
  c.lat_acceleration = within(rounded(savgol_filter(ay, kAccelerationWindow, 2)),
                              -kMaxAbsLatAcceleration, kMaxAbsLatAcceleration);
  c.jerk_magnitude = within(jerk(magnitude), -kMaxAbsJerkMagnitude, kMaxAbsJerkMagnitude);
  c.lon_jerk = within(jerk(ax), -kMaxAbsLonJerk, kMaxAbsLonJerk);
  c.yaw_acceleration = within(rounded(savgol_filter(heading, kYawWindow, 3, 2, kStep)),
                              -kMaxAbsYawAcceleration, kMaxAbsYawAcceleration);
  c.yaw_rate = within(rounded(savgol_filter(heading, kYawWindow, 2, 1, kStep)), -kMaxAbsYawRate,
                      kMaxAbsYawRate);
  const bool all = c.lon_acceleration && c.lat_acceleration && c.jerk_magnitude && c.lon_jerk &&
                   c.yaw_acceleration && c.yaw_rate;
  c.score = all ? 1.0 : 0.0;
  return c;
}

}  // namespace sgdrive
