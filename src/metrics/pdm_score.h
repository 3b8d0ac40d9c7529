// The NAVSIM v1.1 PDM score (docs/reference/navsim.md §5 Aggregate, §7).
#pragma once

#include <limits>
#include <vector>

namespace sgdrive {

struct PdmSubScores {
  double no_collision = 0;           // NC ∈ {0, 0.5, 1}, multiplier
  double drivable_area = 0;          // DAC ∈ {0, 1}, multiplier
  double driving_direction = 0;      // DDC ∈ {0, 0.5, 1}, weight 0 in v1.1
  double time_to_collision = 0;      // TTC ∈ {0, 1}, weight 5
  double ego_progress = 0;           // EP ∈ [0, 1], weight 5
  double comfort = 0;                // C ∈ {0, 1}, weight 2
};

// The weights of the weighted average (§5 Aggregate; DDC weighs 0 in v1.1). SGDrive's RL stage
// rewards with EP 10, TTC 5, C 2 (docs/reference/sgdrive.md §9.4).
struct PdmWeights {
  double ego_progress = 5, time_to_collision = 5, comfort = 2;
};

// PDMS = NC·DAC·(5·EP + 5·TTC + 2·C + 0·DDC)/12 with the default weights. Throws Error on a
// sub-score outside [0, 1].
double pdm_score(const PdmSubScores& s, const PdmWeights& weights = {});

// NAVSIM v2's sub-scores (§6, §7), named as its CSV columns.
struct EpdmsSubScores {
  double no_collision = 0;       // no_at_fault_collisions, multiplier
  double drivable_area = 0;      // drivable_area_compliance, multiplier
  double driving_direction = 0;  // driving_direction_compliance, multiplier in v2
  double traffic_light = 0;      // traffic_light_compliance, multiplier
  double ego_progress = 0;       // weight 5
  double time_to_collision = 0;  // time_to_collision_within_bound, weight 5
  double lane_keeping = 0;       // weight 2
  double history_comfort = 0;    // weight 2
  // two_frame_extended_comfort, weight 2; NaN (no previous frame) drops value and weight.
  double extended_comfort = std::numeric_limits<double>::quiet_NaN();
};

// NC·DAC·DDC·TLC.
double epdms_multiplier(const EpdmsSubScores& s);
// The scorer's `pdm_score` column: NC·DAC·DDC·TLC·(5 EP + 5 TTC + 2 LK + 2 HC)/14 (EC excluded).
double epdms_pdm_score(const EpdmsSubScores& s);
// The runner's `score`: NC·DAC·DDC·TLC·(5 EP + 5 TTC + 2 LK + 2 HC + 2 EC)/16, or /14 without EC.
// Both throw Error on a sub-score outside [0, 1] (EC may be NaN).
double epdms_score(const EpdmsSubScores& s);

// The data set's PDMS: the mean of the per-scene scores. Throws Error on an empty list.
double mean_score(const std::vector<double>& scene_scores);

}  // namespace sgdrive
