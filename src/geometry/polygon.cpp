#include "geometry/polygon.h"

#include <algorithm>
#include <cmath>

namespace sgdrive {

bool point_in_ring(const Ring& ring, Vec2 p) {
  bool inside = false;
  for (size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++) {
    const Vec2 &a = ring[i], &b = ring[j];
    if ((a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x)
      inside = !inside;
  }
  return inside;
}

double signed_area(const Ring& ring) {
  double area = 0;
  for (size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++) area += cross(ring[j], ring[i]);
  return area / 2;
}

double distance_to_ring_boundary(const Ring& ring, Vec2 p) {
  double best = 1e300;
  for (size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++) {
    Vec2 a = ring[j], d = ring[i] - a;
    double len2 = dot(d, d);
    double t = len2 > 0 ? std::clamp(dot(p - a, d) / len2, 0.0, 1.0) : 0.0;
    best = std::min(best, distance(p, a + d * t));
  }
  return best;
}

void Bounds::extend(const Bounds& b) {
  if (!b.valid()) return;
  extend(Vec2{b.min_x, b.min_y});
  extend(Vec2{b.max_x, b.max_y});
}

Bounds bounds_of(const Ring& ring) {
  Bounds b;
  for (Vec2 p : ring) b.extend(p);
  return b;
}

}  // namespace sgdrive
