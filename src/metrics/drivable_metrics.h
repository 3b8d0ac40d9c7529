// NAVSIM v1.1's map-compliance sub-metrics (navsim.md §5): DAC, drivable area compliance, and DDC,
// driving direction compliance, from a proposal's per-step geometry (pdm_geometry).
#pragma once

#include "metrics/pdm_geometry.h"

namespace sgdrive {

// {0, 1}: 0 when some corner leaves the drivable area at any step (NON_DRIVABLE).
double drivable_area_compliance(const PdmGeometry& geometry);

// {0, 0.5, 1}: from the most distance the box centre covers on oncoming lanes within 1 s.
double driving_direction_compliance(const PdmGeometry& geometry);

}  // namespace sgdrive
