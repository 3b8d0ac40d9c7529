// The end-to-end NAVSIM v1.1 scorer (docs/reference/navsim.md §2–§5, §7): agent trajectories of one scene ->
// simulated ego states -> NC, DAC, DDC, TTC, EP, C and the PDM score, batched with PDM-Closed's
// reference as NAVSIM batches them (index 0 = PDM-Closed, then the agent's proposals).
#pragma once

#include <functional>
#include <vector>

#include "metrics/metric_cache.h"
#include "metrics/pdm_geometry.h"
#include "metrics/pdm_score.h"

namespace sgdrive {

struct ProposalScore {
  PdmSubScores sub;
  double score = 0;  // PDMS = NC·DAC·(5·EP + 5·TTC + 2·C)/12
};

struct PdmResult {
  std::string token;
  // False when the metric cache has no PDM-Closed reference: EP then takes its "best progress
  // ≤ 5 m" branch (EP = 1 unless NC·DAC = 0, §5 EP), so EP is not comparable with NAVSIM's.
  bool reference_available = false;
  ProposalScore reference;               // PDM-Closed's own scores; zeros when unavailable
  std::vector<ProposalScore> proposals;  // one per agent trajectory, in order
};

// What a submitted trajectory must look like (docs/reference/navsim.md §1: 8 poses at 0.5 s). NAVSIM scores any
// finite pose, however absurd (it fails DAC or NC, and counts); so does this scorer, up to
// kMaxPoseDistance_m from the ego, a bound on the arithmetic rather than on the planner.
constexpr int kTrajectoryPoses = 8;
constexpr double kTrajectoryInterval_s = 0.5;
constexpr double kMaxPoseDistance_m = 1e6;

// Throws Error naming the scene token on a malformed trajectory (pose count, interval,
// non-finite or absurd pose).
void check_trajectory(const Trajectory& trajectory, const std::string& token);

// The v1.1 sub-scores of one simulated proposal but EP, which needs the other proposals of its
// batch (§5 EP), and the raw progress EP is computed from. PDM-Closed selects with it too (§9).
struct PdmEvaluation {
  PdmSubScores sub;  // ego_progress 0 until the batch is known
  double raw_progress = 0;
  double masked_progress() const;  // raw · NC · DAC (§5 EP)
};
PdmEvaluation evaluate_pdm(const std::vector<EgoState>& simulated, const MetricCache& cache);
// The same with the states' geometry given (it depends on the drivable area and the route only, so
// both metric versions can share it).
PdmEvaluation evaluate_pdm(const std::vector<EgoState>& simulated, const PdmGeometry& geometry,
                           const MetricCache& cache);

// The part both scorers share (§3): checks every trajectory, then simulates each of them and
// PDM-Closed's reference (§3.1 step 4: its 51 cached states resampled to 41 like a submission)
// from the cache's current ego state and hands proposal i's 41 states to evaluate(i, states),
// i = trajectories.size() for the reference. Proposals run in parallel (`threads`, 0 = all
// cores), so `evaluate` must write only slot i. Returns whether the cache has a reference;
// errors name the scene token.
bool simulate_proposals(const MetricCache& cache, const std::vector<Trajectory>& trajectories, int threads,
                        const std::function<void(size_t, std::vector<EgoState>)>& evaluate);

// Scores every agent trajectory of one scene. EP normalises each proposal by the max of its own
// and the reference's masked progress (NAVSIM scores [PDM-Closed, agent] pairs, §5 EP), so the
// result for one trajectory does not depend on the others. Proposals are independent: results
// do not depend on `threads` (0 = all cores). Errors name the scene token.
PdmResult score_proposals(const MetricCache& cache, const std::vector<Trajectory>& agent_trajectories,
                          int threads = 1);

}  // namespace sgdrive
