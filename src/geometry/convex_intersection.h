// Whether two convex quadrilaterals intersect (closed sets: touching counts), and how far apart
// they are, with GEOS's answers for the polygons of these rings (Shapely's intersects and
// distance, docs/reference/navsim.md §9, §12) at a fraction of its cost. The scorer asks it of the ego footprint
// and every box near it, at every step of every proposal.
#pragma once

#include "geometry/box.h"
#include "geometry/polygon.h"

namespace sgdrive {

Bounds quad_bounds(const Quad& q);

enum class QuadOverlap { disjoint, intersecting, undecided };

// The separating-axis test over the eight edge normals: two convex polygons are disjoint exactly
// when their projections on one of these axes leave a gap. Decided only when every gap or
// overlap exceeds the rounding of the projections by far (1e-11 of the coordinates' magnitude:
// ten micrometres at UTM coordinates); otherwise — and for degenerate or non-convex quads —
// undecided.
QuadOverlap separating_axes(const Quad& a, const Quad& b);

// separating_axes' answer where it decides, else GEOS's.
bool quads_intersect(const Quad& a, const Quad& b);

// The distance between the polygons of two convex quads as GEOS computes it (Shapely's
// a.distance(b), PDM-Closed's leader gap, docs/reference/navsim.md §9), bit for bit: for clearly disjoint quads
// the minimum of GEOS's segment-to-segment distances over the sixteen edge pairs, with a's edges
// first, as GEOS's DistanceOp takes them; otherwise GEOS itself.
double quad_distance(const Quad& a, const Quad& b);

}  // namespace sgdrive
