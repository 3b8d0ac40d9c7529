// NAVSIM's comfort metrics: v1.1 comfort C (docs/reference/navsim.md §5 C), and v2's history comfort HC and
// two-frame extended comfort EC (§6): bound checks and frame-to-frame consistency of the
// smoothed ego motion.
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
  double score = 0;  // 1 if all six hold, else 0
};

// v1.1 C on the simulated states, taken at 0.1 s spacing (time stamps j·0.1, §5 C).
// Throws Error if fewer than 2 states or a non-finite heading / acceleration.
ComfortChecks comfort_checks(const std::vector<EgoState>& states);

// v2 HC (§6): the six checks with v2's filters (acceleration window 8, jerk derivative window 15,
// lon./lat. acceleration at the box centre) on history_states(past) followed by the simulated
// states, the whole series taken as uniformly spaced at 0.1 s. An empty `past` gives 1 (the
// human scored for the penalty filter has no history). Errors as comfort_checks.
ComfortChecks history_comfort_checks(const std::vector<EgoState>& past, const std::vector<EgoState>& simulated);

// The logged past resampled for HC (§6): at arange(first, last, 0.1 s) time stamps, the last
// sample dropped — 14 states (−1.5 … −0.2 s) for exactly 1.5 s of history. Logged vx, vy, ax,
// ay; steering, yaw rate and yaw acceleration zero. Needs ≥ 2 time-ordered states.
std::vector<EgoState> history_states(const std::vector<EgoState>& past);

// v2 EC of one frame (§6): `current` (simulated at t0) against `previous` (simulated by the same
// agent at t0 − interval): current states 0..n−k−1 vs previous k..n−1, k = round(interval / 0.1 s).
// 1 iff the RMS differences of acceleration magnitude, jerk magnitude, yaw rate and yaw
// acceleration are ≤ 0.7, 0.5, 0.1, 0.1. Throws Error unless 0 < interval < 0.55 s, both have the
// same length > k + 1 and all values are finite.
double extended_comfort(const std::vector<EgoState>& current, const std::vector<EgoState>& previous,
                        int64_t interval_us);

// numpy's np.round(x, 8): round half to even of x·1e8, then divide back.
double round8(double x);

// nuPlan's _phase_unwrap: subtract the cumulative sum of round(Δheading / 2π) multiples of 2π.
std::vector<double> unwrap_headings(const std::vector<double>& headings);

}  // namespace sgdrive
