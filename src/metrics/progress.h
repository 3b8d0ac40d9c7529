// NAVSIM v1.1 ego progress EP (docs/reference/navsim.md §5 EP).
#pragma once

#include <vector>

#include "geometry/polyline.h"
#include "metrics/ego_state.h"

namespace sgdrive {

// Progress below which the best proposal's progress is too small to compare against (v1.1;
// v1.0 used 0.1 m, §12).
constexpr double kMinProgressForRatio = 5.0;

// max(0, proj(centre_last) − proj(centre_first)): arc-length gain of the ego box centre
// (rear axle + 1.461 m along the heading, §3.3) along the route centerline.
// Throws Error on an empty state list or a centerline with fewer than 2 points.
double raw_progress(const std::vector<EgoState>& states, const Polyline& centerline);

// raw progress · NC · DAC of the same proposal (a 0.5 static-object collision halves it).
double masked_progress(double raw, double no_collision, double drivable_area);

// EP from the masked progress of the agent and of PDM-Closed's reference, and the agent's NC·DAC.
double ego_progress_score(double agent_masked, double reference_masked, double agent_multiplier);

// v2 EP (§6): clip(agent_raw / best, 0, 1) if best > 5 m, else 1 — the numerator is the agent's
// unmasked progress; best = max over the scored batch of raw · NC·DAC·DDC·TLC.
double ego_progress_score_v2(double agent_raw, double best_masked);

}  // namespace sgdrive
