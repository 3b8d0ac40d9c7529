#include "geometry/geos_distance.h"

#include <algorithm>
#include <cmath>

namespace sgdrive {
namespace {

double point_distance(Vec2 u, Vec2 v) {  // GEOS's Coordinate::distance
  const double dx = u.x - v.x, dy = u.y - v.y;
  return std::sqrt(dx * dx + dy * dy);
}

bool envelopes_intersect(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  return std::min(c.x, d.x) <= std::max(a.x, b.x) && std::max(c.x, d.x) >= std::min(a.x, b.x) &&
         std::min(c.y, d.y) <= std::max(a.y, b.y) && std::max(c.y, d.y) >= std::min(a.y, b.y);
}

}  // namespace

double geos_point_to_segment(Vec2 p, Vec2 a, Vec2 b) {
  if (a == b) return point_distance(p, a);
  const double len2 = (b.x - a.x) * (b.x - a.x) + (b.y - a.y) * (b.y - a.y);
  const double r = ((p.x - a.x) * (b.x - a.x) + (p.y - a.y) * (b.y - a.y)) / len2;
  if (r <= 0.0) return point_distance(p, a);
  if (r >= 1.0) return point_distance(p, b);
  const double s = ((a.y - p.y) * (b.x - a.x) - (a.x - p.x) * (b.y - a.y)) / len2;
  return std::fabs(s) * std::sqrt(len2);
}

double geos_segment_to_segment(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  if (a == b) return geos_point_to_segment(a, c, d);
  if (c == d) return geos_point_to_segment(d, a, b);
  bool crossing = false;  // GEOS's plain floating-point test
  if (envelopes_intersect(a, b, c, d)) {
    const double denom = (b.x - a.x) * (d.y - c.y) - (b.y - a.y) * (d.x - c.x);
    if (denom != 0) {
      const double r = ((a.y - c.y) * (d.x - c.x) - (a.x - c.x) * (d.y - c.y)) / denom;
      const double s = ((a.y - c.y) * (b.x - a.x) - (a.x - c.x) * (b.y - a.y)) / denom;
      crossing = r >= 0 && r <= 1 && s >= 0 && s <= 1;
    }
  }
  if (crossing) return 0;
  return std::min(std::min(geos_point_to_segment(a, c, d), geos_point_to_segment(b, c, d)),
                  std::min(geos_point_to_segment(c, a, b), geos_point_to_segment(d, a, b)));
}

}  // namespace sgdrive
