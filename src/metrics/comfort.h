// NAVSIM v1.1 comfort C (navsim.md §5 C): six bound checks on the smoothed ego motion.
#pragma once

#include <vector>

#include "metrics/ego_state.h"

namespace sgdrive {

struct ComfortChecks {
  bool lon_acceleration = false;
  bool lat_acceleration = false;
  bool jerk_magnitude = false;
  bool lon_jerk = false;
  bool yaw_acceleration = false;
  bool yaw_rate = false;
  double score = 0;  // C: 1 if all six hold, else 0
};

// The checks on the simulated states, taken at 0.1 s spacing (time stamps j·0.1, §5 C).
// Throws Error if fewer than 2 states or a non-finite heading / acceleration.
ComfortChecks comfort_checks(const std::vector<EgoState>& states);

// numpy's np.round(x, 8): round half to even of x·1e8, then divide back.
double round8(double x);

// nuPlan's _phase_unwrap: subtract the cumulative sum of round(Δheading / 2π) multiples of 2π.
std::vector<double> unwrap_headings(const std::vector<double>& headings);

}  // namespace sgdrive
