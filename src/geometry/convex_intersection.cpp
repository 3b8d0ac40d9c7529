#include "geometry/convex_intersection.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "geometry/geos.h"
#include "geometry/geos_distance.h"

namespace sgdrive {
namespace {

double magnitude(const Quad& a, const Quad& b) {
  double m = 0;
  for (const Quad* q : {&a, &b})
    for (Vec2 p : *q) m = std::max({m, std::abs(p.x), std::abs(p.y)});
  return m;
}

// |v|₁ ≥ |v|: bounds that need no square root.
double l1_norm(Vec2 v) { return std::abs(v.x) + std::abs(v.y); }

// Convex with a clear margin: every turn of the ring goes the same way, by more than the rounding
// of its cross product (edges off by `scale` each).
bool clearly_convex(const Quad& q, double scale) {
  int sign = 0;
  for (size_t i = 0; i < 4; ++i) {
    const Vec2 in = q[(i + 1) % 4] - q[i], out = q[(i + 2) % 4] - q[(i + 1) % 4];
    const double turn = cross(in, out);
    if (std::abs(turn) <= scale * (l1_norm(in) + l1_norm(out))) return false;
    const int s = turn > 0 ? 1 : -1;
    if (sign != 0 && s != sign) return false;
    sign = s;
  }
  return true;
}

struct Interval {
  double min = 1e300, max = -1e300;
};

Interval projection(const Quad& q, Vec2 axis) {
  Interval r;
  for (Vec2 p : q) {
    const double d = dot(p, axis);
    r.min = std::min(r.min, d);
    r.max = std::max(r.max, d);
  }
  return r;
}

}  // namespace

Bounds quad_bounds(const Quad& q) {
  Bounds b;
  for (Vec2 p : q) b.extend(p);
  return b;
}

QuadOverlap separating_axes(const Quad& a, const Quad& b) {
  // At coordinates of magnitude M the edges are exact or off by ulps of M; a projection is off by
  // a few ulps of M·|axis|, and an axis off by ulps of M moves a gap between points d metres apart
  // by d ulps of M. 1e-11·M is thousands of times either for boxes up to tens of metres.
  const double scale = 1e-11 * (1 + magnitude(a, b));
  if (!clearly_convex(a, scale) || !clearly_convex(b, scale)) return QuadOverlap::undecided;
  bool clear_overlap_everywhere = true;
  for (const Quad* q : {&a, &b})
    for (size_t i = 0; i < 4; ++i) {
      const Vec2 edge = (*q)[(i + 1) % 4] - (*q)[i];
      const Vec2 axis{-edge.y, edge.x};
      const double tolerance = scale * l1_norm(axis);
      const Interval pa = projection(a, axis), pb = projection(b, axis);
      const double overlap = std::min(pa.max, pb.max) - std::max(pa.min, pb.min);  // < 0: a gap
      if (overlap < -tolerance) return QuadOverlap::disjoint;
      if (overlap <= tolerance) clear_overlap_everywhere = false;
    }
  return clear_overlap_everywhere ? QuadOverlap::intersecting : QuadOverlap::undecided;
}

bool quads_intersect(const Quad& a, const Quad& b) {
  const QuadOverlap overlap = separating_axes(a, b);
  if (overlap != QuadOverlap::undecided) return overlap == QuadOverlap::intersecting;
  return Geometry::quad(a).intersects(Geometry::quad(b));
}

double quad_distance(const Quad& a, const Quad& b) {
  if (separating_axes(a, b) != QuadOverlap::disjoint)
    return Geometry::quad(a).distance(Geometry::quad(b));
  double distance = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < 4; ++i)
    for (size_t j = 0; j < 4; ++j)
      distance = std::min(distance, geos_segment_to_segment(a[i], a[(i + 1) % 4], b[j], b[(j + 1) % 4]));
  return distance;
}

}  // namespace sgdrive
