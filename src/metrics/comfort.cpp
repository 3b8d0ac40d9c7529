#include "metrics/comfort.h"

#include <cmath>

#include "common/error.h"
#include "metrics/resample.h"
#include "metrics/savgol.h"
#include "scene/ego_vehicle.h"

namespace sgdrive {
namespace {

constexpr double kStep = 0.1;  // s between states (§5 C, §6)
constexpr int64_t kStepUs = 100000;

// Bounds of the §5 C table (NAVSIM's pdm_comfort_metrics), shared by HC.
constexpr double kMinLonAcceleration = -4.05, kMaxLonAcceleration = 2.40;
constexpr double kMaxAbsLatAcceleration = 4.89;
constexpr double kMaxAbsJerkMagnitude = 8.37;
constexpr double kMaxAbsLonJerk = 4.13;
constexpr double kMaxAbsYawAcceleration = 1.93;
constexpr double kMaxAbsYawRate = 0.95;

// EC thresholds on the RMS differences (§6 EC).
constexpr double kMaxRmsAcceleration = 0.7, kMaxRmsJerk = 0.5, kMaxRmsYawRate = 0.1, kMaxRmsYawAcceleration = 0.1;

// Savitzky–Golay windows; savgol_filter clips each to the number of states.
constexpr int kJerkAccelerationWindow = 8;  // the acceleration that the jerk differentiates
constexpr int kYawWindow = 5;

// Where v1's C and v2's HC differ (§5 C, §6 HC).
struct ComfortFilters {
  int acceleration_window;    // lon./lat. acceleration checks
  int jerk_window;            // derivative of the window-8 smoothed acceleration
  bool center_accelerations;  // lon./lat. acceleration (and lon. jerk) at the box centre
};
constexpr ComfortFilters kComfortFilters{41, 41, false};
constexpr ComfortFilters kHistoryComfortFilters{8, 15, true};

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

std::vector<double> smoothed_acceleration(const std::vector<double>& acceleration) {
  return rounded(savgol_filter(acceleration, kJerkAccelerationWindow, 2));
}

std::vector<double> jerk(const std::vector<double>& acceleration, int window) {
  return rounded(savgol_filter(smoothed_acceleration(acceleration), window, 2, 1, kStep));
}

std::vector<double> yaw_rate(const std::vector<double>& unwrapped_heading) {
  return rounded(savgol_filter(unwrapped_heading, kYawWindow, 2, 1, kStep));
}

// The per-state series the checks smooth.
struct MotionSeries {
  std::vector<double> lon_acceleration, lat_acceleration, acceleration_magnitude, heading;
};

MotionSeries motion_series(const std::vector<EgoState>& states, bool center_accelerations) {
  MotionSeries m;
  for (std::vector<double>* series : {&m.lon_acceleration, &m.lat_acceleration, &m.acceleration_magnitude, &m.heading})
    series->reserve(states.size());
  for (size_t i = 0; i < states.size(); ++i) {
    const EgoState& s = states[i];
    require(std::isfinite(s.ax) && std::isfinite(s.ay) && std::isfinite(s.heading) &&
                std::isfinite(s.yaw_rate) && std::isfinite(s.yaw_acceleration),
            "comfort: state {} has a non-finite acceleration, heading or yaw rate", i);
    // §6: NAVSIM's rigid-body shift to the box centre as written, a_x + d·ω² + d·α, a_y unchanged.
    const double d = ego_vehicle::kRearAxleToCenter;
    const double shift = center_accelerations ? d * s.yaw_rate * s.yaw_rate + d * s.yaw_acceleration : 0;
    m.lon_acceleration.push_back(s.ax + shift);
    m.lat_acceleration.push_back(s.ay);
    m.acceleration_magnitude.push_back(std::hypot(s.ax, s.ay));  // rear axle in v1 and v2
    m.heading.push_back(s.heading);
  }
  m.heading = unwrap_headings(m.heading);
  return m;
}

ComfortChecks checks(const std::vector<EgoState>& states, const ComfortFilters& f) {
  require(states.size() >= 2, "comfort: need at least 2 states, got {}", states.size());
  const MotionSeries m = motion_series(states, f.center_accelerations);
  ComfortChecks c;
  c.lon_acceleration = within(rounded(savgol_filter(m.lon_acceleration, f.acceleration_window, 2)),
                              kMinLonAcceleration, kMaxLonAcceleration);
  c.lat_acceleration = within(rounded(savgol_filter(m.lat_acceleration, f.acceleration_window, 2)),
                              -kMaxAbsLatAcceleration, kMaxAbsLatAcceleration);
  c.jerk_magnitude = within(jerk(m.acceleration_magnitude, f.jerk_window), -kMaxAbsJerkMagnitude, kMaxAbsJerkMagnitude);
  c.lon_jerk = within(jerk(m.lon_acceleration, f.jerk_window), -kMaxAbsLonJerk, kMaxAbsLonJerk);
  c.yaw_acceleration = within(rounded(savgol_filter(m.heading, kYawWindow, 3, 2, kStep)),
                              -kMaxAbsYawAcceleration, kMaxAbsYawAcceleration);
  c.yaw_rate = within(yaw_rate(m.heading), -kMaxAbsYawRate, kMaxAbsYawRate);
  const bool all = c.lon_acceleration && c.lat_acceleration && c.jerk_magnitude && c.lon_jerk &&
                   c.yaw_acceleration && c.yaw_rate;
  c.score = all ? 1.0 : 0.0;
  return c;
}

// EC's four features (§6 EC, NAVSIM's extract_features): note the yaw acceleration's poly 2.
struct ComfortFeatures {
  std::vector<double> acceleration, jerk, yaw_rate, yaw_acceleration;
};

ComfortFeatures comfort_features(const std::vector<EgoState>& states) {
  const MotionSeries m = motion_series(states, false);
  constexpr int kEcJerkWindow = 15;
  return {smoothed_acceleration(m.acceleration_magnitude), jerk(m.acceleration_magnitude, kEcJerkWindow),
          yaw_rate(m.heading), rounded(savgol_filter(m.heading, kYawWindow, 2, 2, kStep))};
}

double rms_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += (a[i] - b[i]) * (a[i] - b[i]);
  return std::sqrt(sum / double(a.size()));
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

ComfortChecks comfort_checks(const std::vector<EgoState>& states) { return checks(states, kComfortFilters); }

std::vector<EgoState> history_states(const std::vector<EgoState>& past) {
  require(past.size() >= 2, "history comfort: need at least 2 past states, got {}", past.size());
  const int64_t first = past.front().time_us, last = past.back().time_us;
  std::vector<int64_t> times_us;
  for (int64_t t = first; t < last; t += kStepUs) times_us.push_back(t);  // numpy.arange(first, last, 0.1 s)
  if (!times_us.empty()) times_us.pop_back();                            // NAVSIM drops the last sample
  std::vector<EgoState> states = interpolate_states_at(past, times_us);
  for (EgoState& s : states) s.steering_angle = 0;
  return states;
}

ComfortChecks history_comfort_checks(const std::vector<EgoState>& past, const std::vector<EgoState>& simulated) {
  if (past.empty()) {
    ComfortChecks all_pass{true, true, true, true, true, true, 1.0};
    return all_pass;
  }
  std::vector<EgoState> padded = history_states(past);
  padded.insert(padded.end(), simulated.begin(), simulated.end());
  return checks(padded, kHistoryComfortFilters);
}

double extended_comfort(const std::vector<EgoState>& current, const std::vector<EgoState>& previous,
                        int64_t interval_us) {
  // §6 EC: NAVSIM asserts 0 < interval < 0.55 s and overlaps round(interval / 0.1 s) steps.
  require(interval_us > 0 && interval_us < 550000, "extended comfort: frames {} us apart, need (0, 0.55 s)",
          interval_us);
  require(current.size() == previous.size(), "extended comfort: {} current vs {} previous states", current.size(),
          previous.size());
  const size_t shift = size_t(std::nearbyint(double(interval_us) / double(kStepUs)));  // Python's round()
  require(shift >= 1 && current.size() >= shift + 2, "extended comfort: {} states cannot overlap by {} steps",
          current.size(), shift);
  const ComfortFeatures now = comfort_features({current.begin(), current.end() - shift});
  const ComfortFeatures before = comfort_features({previous.begin() + shift, previous.end()});
  const bool consistent = rms_difference(now.acceleration, before.acceleration) <= kMaxRmsAcceleration &&
                          rms_difference(now.jerk, before.jerk) <= kMaxRmsJerk &&
                          rms_difference(now.yaw_rate, before.yaw_rate) <= kMaxRmsYawRate &&
                          rms_difference(now.yaw_acceleration, before.yaw_acceleration) <= kMaxRmsYawAcceleration;
  return consistent ? 1.0 : 0.0;
}

}  // namespace sgdrive
