// The NAVSIM v1.1 PDM score (navsim.md §5 Aggregate, §7).
#pragma once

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

// PDMS = NC·DAC·(5·EP + 5·TTC + 2·C + 0·DDC)/12. Throws Error on a sub-score outside [0, 1].
double pdm_score(const PdmSubScores& s);

// The data set's PDMS: the mean of the per-scene scores. Throws Error on an empty list.
double mean_score(const std::vector<double>& scene_scores);

}  // namespace sgdrive
