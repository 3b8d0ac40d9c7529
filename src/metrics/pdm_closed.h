// PDM-Closed, NAVSIM's reference planner (docs/reference/navsim.md §9), run once per scene at caching time: 15
// IDM proposals (3 lateral offsets × 5 target speeds) along the route centerline against its own
// constant-velocity forecast, simulated and scored with the default scorer; the best one's
// unsimulated states are the metric cache's reference trajectory (EP normalises against it, §5).
#pragma once

#include <vector>

#include "metrics/ego_state.h"
#include "metrics/metric_cache.h"
#include "metrics/observation.h"
#include "metrics/pdm_geometry.h"
#include "scene/scene.h"

namespace sgdrive {

// The reference trajectory: 0..5 s at 0.1 s (docs/reference/navsim.md §8 `trajectory`).
constexpr int kPdmClosedStates = 51;

// What PDM-Closed sees of a scene's current frame (its route and centerline come from the metric
// cache).
struct PdmClosedInput {
  EgoState ego;                                    // current state, stamped with the frame's time
  double speed_limit_mps = 15;                     // of the starting lane; 15 m/s when unknown (§9)
  std::vector<WorldObject> objects;                // current annotations, world frame
  std::vector<OccupancyMap::RedLight> red_lights;  // on-route lane connectors with a red light
};

// The pieces above from the scene's current frame and its metric cache: the ego as NAVSIM loads it,
// the speed limit of the cache's starting lane (§9 "Starting lane"), the red lights on the lane
// connectors of the corrected route.
PdmClosedInput pdm_closed_input(const Scene& scene, const MetricCache& cache);

// PDM-Closed's own forecast (§9): objects within 100 m of the ego box centre (at most 50 vehicles,
// 25 pedestrians, 10 bicycles, 50 static objects, nearest first), agents at constant speed along
// their heading, a map every 0.2 s serving two 0.1 s indices, red lights always present: 51 steps.
// Objects overlapping the initial footprint are left out: they are PDM-Closed's initial-collision
// list, which its leader search and its NC and TTC ignore alike. Red lights the ego is fully
// inside are on that list too but stay: the leader search skips them, v2's TLC does not.
Observation pdm_closed_forecast(const PdmClosedInput& input);

// The 15 proposals' unsimulated states (x, y, heading; velocities zero), 51 each, in NAVSIM's
// order: path-major (centerline, its parallel copies at −1 m and +1 m), then target-speed
// fractions 0.2 … 1.0. Poses are the paths interpolated at the IDM progress.
std::vector<std::vector<EgoState>> pdm_closed_proposals(const PdmClosedInput& input, const DiscretePath& centerline,
                                                        const Observation& forecast);

// The proposals along the cache's centerline with their first 41 states simulated (§3.4–3.5) from
// the ego state, and the simulated states' geometry on the cache's drivable area and route.
struct PdmClosedProposals {
  std::vector<std::vector<EgoState>> states;     // 15 × 51, as pdm_closed_proposals
  std::vector<std::vector<EgoState>> simulated;  // 15 × 41
  std::vector<PdmGeometry> geometry;             // of `simulated`
};
PdmClosedProposals simulated_pdm_closed_proposals(const PdmClosedInput& input, const Observation& forecast,
                                                  const MetricCache& cache);

// The selected proposal (51 states): scored against `forecast_cache` — the scene's metric cache
// with its observation replaced by pdm_closed_forecast(input) — by the cache version's scorer
// (v1.1's PDM score, or v2's pdm_score without history), EP normalised among the proposals; the
// arg-max (first on ties) wins.
std::vector<EgoState> select_pdm_closed_proposal(const PdmClosedProposals& proposals, const MetricCache& forecast_cache);

// Both steps. Throws Error if the centerline has fewer than 2 points.
std::vector<EgoState> pdm_closed_trajectory(const PdmClosedInput& input, const MetricCache& forecast_cache);

// One scene's PDM-Closed up to the selection. Input, forecast and proposals do not depend on the
// metric version (PDM-Closed plans against its own forecast, not the ground truth), so the caches
// of both versions share one run; only the selection is per cache.
struct PdmClosedRun {
  PdmClosedInput input;
  Observation forecast;
  PdmClosedProposals proposals;
};
PdmClosedRun run_pdm_closed(const Scene& scene, const MetricCache& cache);

// Fills cache.reference_trajectory from the run (the forecast is swapped into the cache while
// scoring, and back).
void add_pdm_closed_reference(PdmClosedRun& run, MetricCache& cache);

// Both, for one cache (the cache must be build_metric_cache(scene, ...)).
void add_pdm_closed_reference(const Scene& scene, MetricCache& cache);

}  // namespace sgdrive
