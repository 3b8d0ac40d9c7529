// Per-step geometry of one simulated proposal shared by NC, DAC, DDC and TTC (docs/reference/navsim.md §3.3, §4):
// the ego footprint and the drivable-area flags MULTIPLE_LANES, NON_DRIVABLE, ONCOMING and
// "rear axle in intersection".
#pragma once

#include <vector>

#include "geometry/box.h"
#include "metrics/ego_state.h"
#include "metrics/metric_cache.h"

namespace sgdrive {

struct PdmStep {
  SE2 rear_axle;
  Quad corners;                 // FL, RL, RR, FR (docs/reference/navsim.md §3.3)
  Vec2 center;                  // the box centre, NAVSIM's 5th point
  bool multiple_lanes = false;
  bool non_drivable = false;
  bool oncoming = false;
  bool in_intersection = false;         // of the rear axle (TTC, §5)
  bool center_in_intersection = false;  // of the box centre (v2 DDC and LK, §6)
};

struct PdmGeometry {
  std::vector<PdmStep> steps;  // one per simulated state
};

PdmGeometry pdm_geometry(const std::vector<EgoState>& states, const MetricCache& cache);

// docs/reference/navsim.md §4: arccos of the cosine between the pose's heading and the direction to p, unclamped
// as in NAVSIM's numpy code; NaN when p coincides with the pose, so both tests below are false.
double relative_angle(const SE2& pose, Vec2 p);
inline bool is_ahead(const SE2& pose, Vec2 p) { return relative_angle(pose, p) < M_PI / 6; }
inline bool is_behind(const SE2& pose, Vec2 p) { return relative_angle(pose, p) > 5 * M_PI / 6; }

}  // namespace sgdrive
