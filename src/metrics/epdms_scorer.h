// The NAVSIM v2 scorer (docs/reference/navsim.md §6, §7): agent trajectories of one scene -> simulated ego
// states -> NC, DAC, DDC, TLC, EP, TTC, LK, HC, the human false-positive filter and EPDMS; plus
// the two-frame extended comfort EC, which couples consecutive frames of a log and is therefore
// computed after all frames are scored (extended_comfort_per_frame).
#pragma once

#include <string>
#include <vector>

#include "metrics/ego_state.h"
#include "metrics/metric_cache.h"
#include "metrics/pdm_geometry.h"
#include "metrics/pdm_score.h"

namespace sgdrive {

struct EpdmsProposal {
  EpdmsSubScores sub;                // after the human filter; EC NaN until set_extended_comfort
  // The scorer's `pdm_score` column: EC excluded (/14), and computed before the human filter, as
  // NAVSIM writes it (docs/reference/navsim.md §12); `score` uses the filtered sub-scores.
  double pdm_score = 0;
  double score = 0;                  // epdms_score(sub)
  std::vector<EgoState> simulated;   // the 41 simulated states EC compares across frames
};

struct EpdmsResult {
  std::string token;
  bool reference_available = false;  // as PdmResult: without it EP cannot exceed its "≤ 5 m" branch
  EpdmsProposal reference;           // PDM-Closed's own scores; zeros when unavailable
  // The human filter ran: the cache holds the logged human trajectory (original scenes, §6).
  bool human_filter_applied = false;
  EpdmsSubScores human;              // the human's scores (batch of one, no history: HC = 1)
  std::vector<EpdmsProposal> proposals;  // one per agent trajectory, in order
};

// The v2 sub-scores of one simulated proposal but EP, which needs the other proposals of its batch
// (§6 EP), and the raw progress EP is computed from; HC prepends `past` (none: HC = 1). PDM-Closed
// selects with it on a v2 cache (§9), as NAVSIM v2's planner scores with the v2 scorer.
struct EpdmsEvaluation {
  EpdmsSubScores sub;  // ego_progress 0 until the batch is known
  double raw_progress = 0;
  double masked_progress() const;  // raw · NC · DAC · DDC · TLC
};
EpdmsEvaluation evaluate_epdms(const std::vector<EgoState>& simulated, const MetricCache& cache,
                               const std::vector<EgoState>& past);
// The same with the states' geometry given.
EpdmsEvaluation evaluate_epdms(const std::vector<EgoState>& simulated, const PdmGeometry& geometry,
                               const MetricCache& cache, const std::vector<EgoState>& past);

// Scores every agent trajectory of a v2 metric cache. As score_proposals (scorer.h): each agent
// proposal is batched with PDM-Closed's reference only, so results do not depend on the others
// nor on `threads`. With `human_penalty_filter` (NAVSIM's default), every sub-score the human
// gets exactly 0 on is replaced by 1 in the agent's, and the scores are recomputed from the
// filtered values (the post-2025-09 behaviour, §6). Errors name the scene token.
EpdmsResult score_proposals_epdms(const MetricCache& cache, const std::vector<Trajectory>& agent_trajectories,
                                  int threads = 1, bool human_penalty_filter = true);

// One scored frame, for EC.
struct ScoredFrame {
  std::string log_name;
  int64_t timestamp_us = 0;                         // the scene's current frame
  const std::vector<EgoState>* simulated = nullptr;  // the agent's simulated states
};

// EC of every frame (§6, NAVSIM's one-stage runner): the frames of each log in time order; a
// frame whose predecessor started at most 0.55 s earlier gets extended_comfort(frame,
// predecessor), every other frame NaN. Output in input order; independent of that order.
std::vector<double> extended_comfort_per_frame(const std::vector<ScoredFrame>& frames);

// Sets EC (NaN allowed) and recomputes the proposal's score.
void set_extended_comfort(EpdmsProposal& proposal, double extended_comfort);

}  // namespace sgdrive
