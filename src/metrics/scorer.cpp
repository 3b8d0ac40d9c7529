#include "metrics/scorer.h"

#include <cmath>

#include "common/error.h"
#include "common/parallel.h"
#include "metrics/collision_metrics.h"
#include "metrics/comfort.h"
#include "metrics/drivable_metrics.h"
#include "metrics/pdm_geometry.h"
#include "metrics/progress.h"
#include "metrics/resample.h"
#include "metrics/simulate.h"

namespace sgdrive {
namespace {

// Every sub-score but EP, which needs the other proposal's progress, plus the raw progress.
struct Evaluated {
  PdmSubScores sub;
  double raw_progress = 0;
};

Evaluated evaluate(const std::vector<EgoState>& states, const MetricCache& cache) {
  const PdmGeometry geometry = pdm_geometry(states, cache);
  Evaluated e;
  e.sub.no_collision = no_at_fault_collisions(states, geometry, cache);
  e.sub.drivable_area = drivable_area_compliance(geometry);
  e.sub.driving_direction = driving_direction_compliance(geometry);
  e.sub.time_to_collision = time_to_collision_within_bound(states, geometry, cache);
  e.sub.comfort = comfort_checks(states).score;
  e.raw_progress = raw_progress(states, cache.centerline);
  return e;
}

double masked(const Evaluated& e) {
  return masked_progress(e.raw_progress, e.sub.no_collision, e.sub.drivable_area);
}

ProposalScore finish(const Evaluated& e, double reference_masked) {
  ProposalScore p;
  p.sub = e.sub;
  p.sub.ego_progress =
      ego_progress_score(masked(e), reference_masked, e.sub.no_collision * e.sub.drivable_area);
  p.score = pdm_score(p.sub);
  return p;
}

}  // namespace

void check_trajectory(const Trajectory& trajectory, const std::string& token) {
  require(int(trajectory.poses.size()) == kTrajectoryPoses, "scene {}: trajectory has {} poses, expected {}",
          token, trajectory.poses.size(), kTrajectoryPoses);
  require(std::abs(trajectory.interval_s - kTrajectoryInterval_s) < 1e-9,
          "scene {}: trajectory interval is {} s, expected {} s", token, trajectory.interval_s,
          kTrajectoryInterval_s);
  for (size_t i = 0; i < trajectory.poses.size(); ++i) {
    const SE2& p = trajectory.poses[i];
    require(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.heading),
            "scene {}: trajectory pose {} is not finite ({}, {}, {})", token, i, p.x, p.y, p.heading);
    require(std::hypot(p.x, p.y) <= kMaxPoseDistance_m,
            "scene {}: trajectory pose {} is {:.1f} m from the ego (more than {} m in 4 s)", token, i,
            std::hypot(p.x, p.y), kMaxPoseDistance_m);
  }
}

PdmResult score_proposals(const MetricCache& cache, const std::vector<Trajectory>& agent_trajectories,
                          int threads) {
  for (const Trajectory& t : agent_trajectories) check_trajectory(t, cache.token);
  PdmResult result;
  result.token = cache.token;
  try {
    const EgoState current = logged_ego_state(cache.ego, cache.timestamp_us);
    std::vector<Evaluated> agents(agent_trajectories.size());
    parallel_for(agents.size(), threads, [&](size_t i) {
      agents[i] = evaluate(simulate_submission(current, cache.timestamp_us, agent_trajectories[i]), cache);
    });

    double reference_masked = 0;  // absent reference: EP's "≤ 5 m" branch unless the agent exceeds it
    result.reference_available = !cache.reference_trajectory.empty();
    if (result.reference_available) {
      // §3.1 step 4: the cached 51 states are resampled to 41 like a submission, then simulated.
      const Evaluated reference = evaluate(
          simulate_trajectory(current, interpolate_states(cache.reference_trajectory, cache.timestamp_us)), cache);
      reference_masked = masked(reference);
      result.reference = finish(reference, reference_masked);
    }
    for (const Evaluated& e : agents) result.proposals.push_back(finish(e, reference_masked));
  } catch (const Error& e) {
    fail("scene {}: {}", cache.token, e.what());
  }
  return result;
}

}  // namespace sgdrive
