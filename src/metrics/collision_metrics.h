// NAVSIM v1.1's collision sub-metrics (docs/reference/navsim.md §5): NC, no at-fault collision, and TTC, time to
// collision within bound, of one simulated proposal against the metric cache's observation.
#pragma once

#include <vector>

#include "metrics/ego_state.h"
#include "metrics/metric_cache.h"
#include "metrics/pdm_geometry.h"

namespace sgdrive {

// {0, 0.5, 1}: 0 for an at-fault collision with a vehicle, pedestrian or bicycle, 0.5 with a
// static object, else 1. `geometry` = pdm_geometry(states, cache).
double no_at_fault_collisions(const std::vector<EgoState>& states, const PdmGeometry& geometry,
                              const MetricCache& cache);

// {0, 1}: 0 when the footprint projected 0, 0.3, 0.6 or 0.9 s ahead at constant speed meets a
// track ahead (or, off a single lane or in an intersection, one not behind). Only steps t whose
// 0.9 s projection has an observation map are evaluated: all 41 with v1's 51 maps, t = 0..31 with
// v2's 41 (§6 TTC).
double time_to_collision_within_bound(const std::vector<EgoState>& states,
                                      const PdmGeometry& geometry, const MetricCache& cache);

// NAVSIM v2 TLC (§6): {0, 1}, 0 when the footprint touches a red-light polygon at any step.
double traffic_light_compliance(const PdmGeometry& geometry, const MetricCache& cache);

}  // namespace sgdrive
