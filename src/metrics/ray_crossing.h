// Point-in-polygon as GEOS decides it (docs/reference/navsim.md §4: Shapely's polygon.contains(Point), strict
// interior), in plain doubles and without building GEOS geometries: GEOS's ray-crossing rule
// (RayCrossingCounter) with the floating-point filter of its orientation predicate. Where the
// filter cannot decide — the point lies within rounding of an edge's line, where GEOS switches to
// double-double arithmetic — the answer is `undecided` and the caller asks GEOS itself, so every
// answer is GEOS's.
#pragma once

#include <cstdint>
#include <vector>

#include "geometry/polygon.h"

namespace sgdrive {

enum class RingLocation { interior, boundary, exterior, undecided };

// A ring with its edges bucketed by y, so that a point meets only the edges whose y-range holds
// it (GEOS's IndexedPointInAreaLocator does the same with an interval tree): map polygons have
// hundreds of vertices.
class IndexedRing {
 public:
  explicit IndexedRing(const Ring& ring);  // closed here unless its last vertex is the first

  const Ring& closed_ring() const { return ring_; }
  const Bounds& bounds() const { return bounds_; }
  RingLocation locate(Vec2 p) const {  // inline: most queries end at the bounds
    return bounds_.contains(p) ? locate_within_bounds(p) : RingLocation::exterior;
  }

 private:
  size_t bucket(double y) const;
  RingLocation locate_within_bounds(Vec2 p) const;

  Ring ring_;  // edge i runs from ring_[i] to ring_[i + 1]
  Bounds bounds_;
  double buckets_per_metre_ = 0;  // 0: a flat ring, one bucket
  // The edges whose y-range touches bucket b: bucket_edges_[bucket_start_[b] … bucket_start_[b + 1]).
  std::vector<uint32_t> bucket_start_;
  std::vector<uint32_t> bucket_edges_;
};

}  // namespace sgdrive
