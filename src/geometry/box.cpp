#include "geometry/box.h"

#include <algorithm>
#include <cmath>

namespace sgdrive {

Quad OrientedBox::corners() const {
  const Vec2 forward = center.forward();  // left() is its perpendicular: one sin/cos, not two
  Vec2 f = forward * (length / 2), l = forward.perp() * (width / 2), c = center.position();
  return {c + f + l, c - f + l, c - f - l, c + f - l};
}

bool OrientedBox::contains(Vec2 p) const {
  Vec2 q = center.to_local(p);
  return std::abs(q.x) <= length / 2 && std::abs(q.y) <= width / 2;
}

bool OrientedBox::overlaps(const OrientedBox& other) const {
  auto a = corners(), b = other.corners();
  const Vec2 axes[4] = {center.forward(), center.left(), other.center.forward(), other.center.left()};
  for (Vec2 axis : axes) {
    double amin = 1e300, amax = -1e300, bmin = 1e300, bmax = -1e300;
    for (Vec2 p : a) amin = std::min(amin, dot(p, axis)), amax = std::max(amax, dot(p, axis));
    for (Vec2 p : b) bmin = std::min(bmin, dot(p, axis)), bmax = std::max(bmax, dot(p, axis));
    if (amax < bmin || bmax < amin) return false;
  }
  return true;
}

}  // namespace sgdrive
