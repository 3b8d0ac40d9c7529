#include "metrics/epdms_scorer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "common/error.h"
#include "metrics/collision_metrics.h"
#include "metrics/comfort.h"
#include "metrics/drivable_metrics.h"
#include "metrics/pdm_geometry.h"
#include "metrics/progress.h"
#include "metrics/scorer.h"

namespace sgdrive {
namespace {

// A proposal's evaluation and the simulated states EC compares across frames.
struct Evaluated {
  EpdmsEvaluation e;
  std::vector<EgoState> simulated;
};

EpdmsProposal finish(Evaluated e, double best_masked) {
  EpdmsProposal p;
  p.sub = e.e.sub;
  p.sub.ego_progress = ego_progress_score_v2(e.e.raw_progress, best_masked);
  p.simulated = std::move(e.simulated);
  return p;
}

// §6 human filter: a sub-score the human fails completely (exactly 0) is not held against the
// agent; a human 0.5 does not trigger it; EC is never filtered.
void apply_human_filter(const EpdmsSubScores& human, EpdmsSubScores& agent) {
  auto filter = [](double human_value, double& agent_value) {
    if (human_value == 0) agent_value = 1;
  };
  filter(human.no_collision, agent.no_collision);
  filter(human.drivable_area, agent.drivable_area);
  filter(human.driving_direction, agent.driving_direction);
  filter(human.traffic_light, agent.traffic_light);
  filter(human.ego_progress, agent.ego_progress);
  filter(human.time_to_collision, agent.time_to_collision);
  filter(human.lane_keeping, agent.lane_keeping);
  filter(human.history_comfort, agent.history_comfort);
}

constexpr int64_t kMaxFrameGapUs = 550000;  // §6 EC: start times at most 0.55 s apart

}  // namespace

double EpdmsEvaluation::masked_progress() const { return raw_progress * epdms_multiplier(sub); }

EpdmsEvaluation evaluate_epdms(const std::vector<EgoState>& states, const MetricCache& cache,
                               const std::vector<EgoState>& past) {
  return evaluate_epdms(states, pdm_geometry(states, cache), cache, past);
}

EpdmsEvaluation evaluate_epdms(const std::vector<EgoState>& states, const PdmGeometry& geometry,
                               const MetricCache& cache, const std::vector<EgoState>& past) {
  EpdmsEvaluation e;
  e.sub.no_collision = no_at_fault_collisions(states, geometry, cache);
  e.sub.drivable_area = drivable_area_compliance(geometry);
  e.sub.driving_direction = driving_direction_compliance(geometry, NavsimVersion::v2);
  e.sub.traffic_light = traffic_light_compliance(geometry, cache);
  e.sub.time_to_collision = time_to_collision_within_bound(states, geometry, cache);
  e.sub.lane_keeping = lane_keeping(geometry, cache.centerline.line());
  e.sub.history_comfort = history_comfort_checks(past, states).score;
  e.raw_progress = raw_progress(states, cache.centerline.line());
  return e;
}

EpdmsResult score_proposals_epdms(const MetricCache& cache, const std::vector<Trajectory>& agent_trajectories,
                                  int threads, bool human_penalty_filter) {
  require(cache.version == NavsimVersion::v2, "scene {}: EPDMS needs a v2 metric cache (docs/reference/navsim.md §12)", cache.token);
  EpdmsResult result;
  result.token = cache.token;
  result.human_filter_applied = human_penalty_filter && !cache.human_trajectory.poses.empty();
  // The logged human future is simulated after the agents (slot `human`), then the reference.
  std::vector<Trajectory> batch = agent_trajectories;
  const size_t human = batch.size();
  if (result.human_filter_applied) batch.push_back(cache.human_trajectory);
  std::vector<Evaluated> evaluated(batch.size() + 1);
  result.reference_available =
      simulate_proposals(cache, batch, threads, [&](size_t i, std::vector<EgoState> states) {
        const bool is_human = result.human_filter_applied && i == human;  // no history in its batch: HC = 1 (§6)
        evaluated[i].e = evaluate_epdms(states, cache, is_human ? std::vector<EgoState>{} : cache.past_human_states);
        evaluated[i].simulated = std::move(states);
      });

  double reference_masked = 0;
  if (result.reference_available) {
    Evaluated& reference = evaluated.back();
    reference_masked = reference.e.masked_progress();
    result.reference = finish(std::move(reference), reference_masked);
    result.reference.pdm_score = epdms_pdm_score(result.reference.sub);
    result.reference.score = epdms_score(result.reference.sub);
  }
  // The human is scored alone (§6): no PDM-Closed in its batch, EP normalised by its own progress.
  if (result.human_filter_applied) {
    const double best = evaluated[human].e.masked_progress();
    result.human = finish(std::move(evaluated[human]), best).sub;
  }
  for (size_t i = 0; i < agent_trajectories.size(); ++i) {
    const double best = std::max(evaluated[i].e.masked_progress(), reference_masked);
    EpdmsProposal p = finish(std::move(evaluated[i]), best);
    p.pdm_score = epdms_pdm_score(p.sub);  // NAVSIM's column keeps the value before the filter (§12)
    if (result.human_filter_applied) apply_human_filter(result.human, p.sub);
    p.score = epdms_score(p.sub);
    result.proposals.push_back(std::move(p));
  }
  return result;
}

std::vector<double> extended_comfort_per_frame(const std::vector<ScoredFrame>& frames) {
  std::vector<size_t> order(frames.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    if (frames[a].log_name != frames[b].log_name) return frames[a].log_name < frames[b].log_name;
    if (frames[a].timestamp_us != frames[b].timestamp_us) return frames[a].timestamp_us < frames[b].timestamp_us;
    return a < b;
  });
  std::vector<double> ec(frames.size(), std::numeric_limits<double>::quiet_NaN());
  for (size_t k = 1; k < order.size(); ++k) {
    const ScoredFrame& now = frames[order[k]];
    const ScoredFrame& before = frames[order[k - 1]];
    const int64_t gap = now.timestamp_us - before.timestamp_us;
    if (now.log_name != before.log_name || gap <= 0 || gap > kMaxFrameGapUs) continue;
    require(now.simulated && before.simulated, "extended comfort: frame of log {} has no simulated states",
            now.log_name);
    ec[order[k]] = extended_comfort(*now.simulated, *before.simulated, gap);
  }
  return ec;
}

void set_extended_comfort(EpdmsProposal& proposal, double extended_comfort) {
  proposal.sub.extended_comfort = extended_comfort;
  proposal.score = epdms_score(proposal.sub);
}

}  // namespace sgdrive
