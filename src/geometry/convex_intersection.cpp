#include "geometry/convex_intersection.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "geometry/geos.h"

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

// GEOS's Distance::pointToSegment and Distance::segmentToSegment (GEOS 3.11), operation for
// operation, so that the minimum is GEOS's to the bit.
double point_distance(Vec2 u, Vec2 v) {
  const double dx = u.x - v.x, dy = u.y - v.y;
  return std::sqrt(dx * dx + dy * dy);
}

double point_to_segment(Vec2 p, Vec2 a, Vec2 b) {
  if (a == b) return point_distance(p, a);
  const double len2 = (b.x - a.x) * (b.x - a.x) + (b.y - a.y) * (b.y - a.y);
  const double r = ((p.x - a.x) * (b.x - a.x) + (p.y - a.y) * (b.y - a.y)) / len2;
  if (r <= 0.0) return point_distance(p, a);
  if (r >= 1.0) return point_distance(p, b);
  const double s = ((a.y - p.y) * (b.x - a.x) - (a.x - p.x) * (b.y - a.y)) / len2;
  return std::fabs(s) * std::sqrt(len2);
}

bool envelopes_intersect(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  return std::min(c.x, d.x) <= std::max(a.x, b.x) && std::max(c.x, d.x) >= std::min(a.x, b.x) &&
         std::min(c.y, d.y) <= std::max(a.y, b.y) && std::max(c.y, d.y) >= std::min(a.y, b.y);
}

double segment_to_segment(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  if (a == b) return point_to_segment(a, c, d);
  if (c == d) return point_to_segment(d, a, b);
  bool crossing = false;
  if (envelopes_intersect(a, b, c, d)) {
    const double denom = (b.x - a.x) * (d.y - c.y) - (b.y - a.y) * (d.x - c.x);
    if (denom != 0) {
      const double r = ((a.y - c.y) * (d.x - c.x) - (a.x - c.x) * (d.y - c.y)) / denom;
      const double s = ((a.y - c.y) * (b.x - a.x) - (a.x - c.x) * (b.y - a.y)) / denom;
      crossing = r >= 0 && r <= 1 && s >= 0 && s <= 1;
    }
  }
  if (crossing) return 0;
  return std::min(std::min(point_to_segment(a, c, d), point_to_segment(b, c, d)),
                  std::min(point_to_segment(c, a, b), point_to_segment(d, a, b)));
}

}  // namespace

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
  return Geometry::polygon(Ring(a.begin(), a.end())).intersects(Geometry::polygon(Ring(b.begin(), b.end())));
}

double quad_distance(const Quad& a, const Quad& b) {
  if (separating_axes(a, b) != QuadOverlap::disjoint)
    return Geometry::polygon(Ring(a.begin(), a.end())).distance(Geometry::polygon(Ring(b.begin(), b.end())));
  double distance = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < 4; ++i)
    for (size_t j = 0; j < 4; ++j)
      distance = std::min(distance, segment_to_segment(a[i], a[(i + 1) % 4], b[j], b[(j + 1) % 4]));
  return distance;
}

}  // namespace sgdrive
