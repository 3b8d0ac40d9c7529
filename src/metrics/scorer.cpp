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

ProposalScore finish(const PdmEvaluation& e, double reference_masked) {
  ProposalScore p;
  p.sub = e.sub;
  p.sub.ego_progress =
      ego_progress_score(e.masked_progress(), reference_masked, e.sub.no_collision * e.sub.drivable_area);
  p.score = pdm_score(p.sub);
  return p;
}

}  // namespace

double PdmEvaluation::masked_progress() const {
  return sgdrive::masked_progress(raw_progress, sub.no_collision, sub.drivable_area);
}

PdmEvaluation evaluate_pdm(const std::vector<EgoState>& simulated, const MetricCache& cache) {
  return evaluate_pdm(simulated, pdm_geometry(simulated, cache), cache);
}

PdmEvaluation evaluate_pdm(const std::vector<EgoState>& simulated, const PdmGeometry& geometry,
                           const MetricCache& cache) {
  PdmEvaluation e;
  e.sub.no_collision = no_at_fault_collisions(simulated, geometry, cache);
  e.sub.drivable_area = drivable_area_compliance(geometry);
  e.sub.driving_direction = driving_direction_compliance(geometry);
  e.sub.time_to_collision = time_to_collision_within_bound(simulated, geometry, cache);
  e.sub.comfort = comfort_checks(simulated).score;
  e.raw_progress = raw_progress(simulated, cache.centerline.line());
  return e;
}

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
            "scene {}: trajectory pose {} is {:.1f} m from the ego (more than {:.0f} m)", token, i,
            std::hypot(p.x, p.y), kMaxPoseDistance_m);
  }
}

bool simulate_proposals(const MetricCache& cache, const std::vector<Trajectory>& trajectories, int threads,
                        const std::function<void(size_t, std::vector<EgoState>)>& evaluate) {
  for (const Trajectory& t : trajectories) check_trajectory(t, cache.token);
  const bool with_reference = !cache.reference_trajectory.empty();
  try {
    const EgoState current = logged_ego_state(cache.ego, cache.timestamp_us);
    parallel_for(trajectories.size() + with_reference, threads, [&](size_t i) {
      evaluate(i, i < trajectories.size()
                      ? simulate_submission(current, cache.timestamp_us, trajectories[i])
                      : simulate_trajectory(current, interpolate_states(cache.reference_trajectory, cache.timestamp_us)));
    });
  } catch (const Error& e) {
    fail("scene {}: {}", cache.token, e.what());
  }
  return with_reference;
}

PdmResult score_proposals(const MetricCache& cache, const std::vector<Trajectory>& agent_trajectories,
                          int threads) {
  std::vector<PdmEvaluation> evaluated(agent_trajectories.size() + 1);  // the reference last
  PdmResult result;
  result.token = cache.token;
  result.reference_available = simulate_proposals(
      cache, agent_trajectories, threads,
      [&](size_t i, std::vector<EgoState> states) { evaluated[i] = evaluate_pdm(states, cache); });
  double reference_masked = 0;  // absent reference: EP's "≤ 5 m" branch unless the agent exceeds it
  if (result.reference_available) {
    reference_masked = evaluated.back().masked_progress();
    result.reference = finish(evaluated.back(), reference_masked);
  }
  for (size_t i = 0; i < agent_trajectories.size(); ++i)
    result.proposals.push_back(finish(evaluated[i], reference_masked));
  return result;
}

}  // namespace sgdrive
