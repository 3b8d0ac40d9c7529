#include "metrics/simulate.h"

#include "common/error.h"
#include "common/parallel.h"
#include "metrics/bicycle.h"
#include "metrics/lqr.h"
#include "metrics/resample.h"

namespace sgdrive {

std::vector<EgoState> simulate_trajectory(const EgoState& current,
                                          const std::vector<EgoState>& reference) {
  require(std::isfinite(current.x) && std::isfinite(current.y) && std::isfinite(current.heading) &&
              std::isfinite(current.vx) && std::isfinite(current.ax) &&
              std::isfinite(current.steering_angle) && std::isfinite(current.yaw_rate),
          "simulation: current ego state is not finite");
  LqrTracker tracker(reference);
  std::vector<EgoState> states{current};
  states.reserve(LqrTracker::kNumSteps + 1);
  for (int step = 0; step < LqrTracker::kNumSteps; ++step)
    states.push_back(propagate_bicycle(states.back(), tracker.command(step, states.back()),
                                       kSimulationInterval_s));
  return states;
}

std::vector<std::vector<EgoState>> simulate_trajectories(
    const EgoState& current, const std::vector<std::vector<EgoState>>& references, int threads) {
  std::vector<std::vector<EgoState>> simulated(references.size());
  parallel_for(references.size(), resolve_threads(threads),
               [&](size_t i) { simulated[i] = simulate_trajectory(current, references[i]); });
  return simulated;
}

std::vector<EgoState> simulate_submission(const EgoState& current, int64_t t0_us,
                                          const Trajectory& trajectory) {
  EgoState start = current;
  start.time_us = t0_us;
  return simulate_trajectory(start, resample_trajectory(start, t0_us, trajectory));
}

}  // namespace sgdrive
