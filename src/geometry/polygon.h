// Simple polygons as vertex rings (no repeated closing vertex). Cheap pure-C++ predicates for the
// hot paths of the world simulation; the scorer uses GEOS (geometry/geos.h) for NAVSIM parity.
#pragma once

#include <algorithm>
#include <vector>

#include "geometry/se2.h"

namespace sgdrive {

using Ring = std::vector<Vec2>;

// Even-odd rule; points exactly on an edge may fall either way.
bool point_in_ring(const Ring& ring, Vec2 p);
// Signed area, > 0 for counter-clockwise rings.
double signed_area(const Ring& ring);
double distance_to_ring_boundary(const Ring& ring, Vec2 p);

struct Bounds {
  double min_x = 1e300, min_y = 1e300, max_x = -1e300, max_y = -1e300;
  void extend(Vec2 p) {  // inline: the scorer's candidate scans call these millions of times
    min_x = std::min(min_x, p.x), min_y = std::min(min_y, p.y);
    max_x = std::max(max_x, p.x), max_y = std::max(max_y, p.y);
  }
  void extend(const Bounds& b);
  bool intersects(const Bounds& b) const {
    return min_x <= b.max_x && b.min_x <= max_x && min_y <= b.max_y && b.min_y <= max_y;
  }
  bool contains(Vec2 p) const { return p.x >= min_x && p.x <= max_x && p.y >= min_y && p.y <= max_y; }
  bool valid() const { return min_x <= max_x && min_y <= max_y; }
};
Bounds bounds_of(const Ring& ring);

}  // namespace sgdrive
