// NAVSIM v1.1's map-compliance sub-metrics (docs/reference/navsim.md §5): DAC, drivable area compliance, and DDC,
// driving direction compliance, from a proposal's per-step geometry (pdm_geometry).
#pragma once

#include "geometry/polyline.h"
#include "metrics/observation.h"
#include "metrics/pdm_geometry.h"

namespace sgdrive {

// {0, 1}: 0 when some corner leaves the drivable area at any step (NON_DRIVABLE).
double drivable_area_compliance(const PdmGeometry& geometry);

// {0, 0.5, 1}: from the most distance the box centre covers on oncoming lanes within 1 s.
// v2 (§6) does not count steps whose centre is inside an intersection.
double driving_direction_compliance(const PdmGeometry& geometry, NavsimVersion version = NavsimVersion::v1);

// NAVSIM v2 LK (§6): {0, 1}, 0 once the box centre is more than 0.5 m from the centerline for 20
// consecutive steps (2 s); steps with the centre in an intersection neither count nor reset.
double lane_keeping(const PdmGeometry& geometry, const Polyline& centerline);

}  // namespace sgdrive
