// The metric cache (docs/reference/navsim.md §8): everything the scorer needs about one scene, built once from
// the Scene — the ego's current state, the ground-truth observation, the drivable-area map, the
// route's lanes, PDM-Closed's centerline and the human trajectory.
#pragma once

#include <string>

#include "geometry/discrete_path.h"
#include "metrics/drivable_area.h"
#include "metrics/ego_state.h"
#include "metrics/observation.h"
#include "scene/scene.h"

namespace sgdrive {

struct MetricCache {
  std::string token;
  std::string log_name;
  NavsimVersion version = NavsimVersion::v1;
  // Current ego state (§8): rear-axle pose, vehicle-frame velocity and acceleration; steering 0.
  EgoStatus ego;
  int64_t timestamp_us = 0;
  Observation observation;         // 51 (v1) / 41 (v2) steps at 0.1 s
  DrivableAreaMap drivable_area;   // ±100 m around the ego box centre
  // PDM-Closed's route (§9, pdm_route): the lanes of the corrected route, the lane it starts in
  // (whose speed limit its IDM policies follow) and its centerline.
  RouteLaneIds route_lanes;
  LaneGraphNode starting_lane;
  DiscretePath centerline;
  Trajectory human_trajectory;     // 8 logged poses at 0.5 s in the current ego frame
  // v2 `past_human_trajectory` (§8): the logged ego states of the 4 history frames (−1.5 … 0 s)
  // with their time stamps; history comfort (§6 HC) prepends them. Empty: HC = 1.
  std::vector<EgoState> past_human_states;
  // PDM-Closed's reference trajectory (§9): 51 states at 0.1 s (x, y, heading; velocities zero),
  // filled by pdm_closed.h at caching time; empty until then. EP normalises against it (§5).
  std::vector<EgoState> reference_trajectory;
};

// v2 also removes the objects overlapping the initial ego box from the observation (§6).
MetricCache build_metric_cache(const Scene& scene, NavsimVersion version);

// The ego status as NAVSIM's scene loader holds it (docs/reference/navsim.md §12): velocity and acceleration
// rounded to float32, the world pose kept in float64. Everything the scorer and PDM-Closed read of
// the logged ego goes through it.
EgoStatus navsim_ego_status(const EgoStatus& logged);

// A logged ego status as a scorer state stamped `time_us` (§8: steering and yaw terms zero).
EgoState logged_ego_state(const EgoStatus& ego, int64_t time_us);

}  // namespace sgdrive
