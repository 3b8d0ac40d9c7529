// GEOS's own distance formulas (Distance::pointToSegment, Distance::segmentToSegment, GEOS 3.11),
// reproduced operation for operation: where a threshold or a minimum is taken of a distance that
// NAVSIM gets from Shapely, sgdrive computes the same double without building GEOS geometries.
#pragma once

#include "geometry/se2.h"

namespace sgdrive {

double geos_point_to_segment(Vec2 p, Vec2 a, Vec2 b);
// a-b and c-d as GEOS takes them: the order of the four endpoints matters to the last bit.
double geos_segment_to_segment(Vec2 a, Vec2 b, Vec2 c, Vec2 d);

}  // namespace sgdrive
