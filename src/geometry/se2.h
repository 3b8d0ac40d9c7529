// Planar points and poses (DESIGN.md conventions: metres, radians, heading counter-clockwise
// from +x; double precision everywhere because world coordinates reach ~1e6).
#pragma once

#include <cmath>

namespace sgdrive {

// atan2(sin a, cos a): the angle in (-pi, pi] (docs/reference/navsim.md §0 wrap()).
inline double wrap_angle(double a) { return std::atan2(std::sin(a), std::cos(a)); }

struct Vec2 {
  double x = 0, y = 0;

  Vec2() = default;
  Vec2(double x_, double y_) : x(x_), y(y_) {}
  Vec2 operator+(Vec2 o) const { return {x + o.x, y + o.y}; }
  Vec2 operator-(Vec2 o) const { return {x - o.x, y - o.y}; }
  Vec2 operator*(double s) const { return {x * s, y * s}; }
  Vec2 operator/(double s) const { return {x / s, y / s}; }
  Vec2 operator-() const { return {-x, -y}; }
  Vec2& operator+=(Vec2 o) { x += o.x; y += o.y; return *this; }
  Vec2& operator-=(Vec2 o) { x -= o.x; y -= o.y; return *this; }
  bool operator==(Vec2 o) const { return x == o.x && y == o.y; }
  double norm() const { return std::hypot(x, y); }
  Vec2 normalized() const { double n = norm(); return n > 0 ? Vec2{x / n, y / n} : Vec2{}; }
  Vec2 perp() const { return {-y, x}; }  // rotated +90 degrees (to the left)
  Vec2 rotated(double angle) const {
    double c = std::cos(angle), s = std::sin(angle);
    return {c * x - s * y, s * x + c * y};
  }
};

inline double dot(Vec2 a, Vec2 b) { return a.x * b.x + a.y * b.y; }
inline double cross(Vec2 a, Vec2 b) { return a.x * b.y - a.y * b.x; }
inline double distance(Vec2 a, Vec2 b) { return (a - b).norm(); }
inline Vec2 unit(double heading) { return {std::cos(heading), std::sin(heading)}; }

// A rigid planar transform / pose. As a transform it maps local coordinates into the frame the
// pose is expressed in: world = pose * local.
struct SE2 {
  double x = 0, y = 0, heading = 0;

  SE2() = default;
  SE2(double x_, double y_, double h_) : x(x_), y(y_), heading(h_) {}
  SE2(Vec2 p, double h) : x(p.x), y(p.y), heading(h) {}

  Vec2 position() const { return {x, y}; }
  Vec2 forward() const { return unit(heading); }
  Vec2 left() const { return unit(heading).perp(); }

  // local point -> this pose's parent frame
  Vec2 apply(Vec2 local) const { return position() + local.rotated(heading); }
  // parent-frame point -> local coordinates of this pose
  Vec2 to_local(Vec2 p) const { return (p - position()).rotated(-heading); }

  // this * other: `other` given in this pose's frame, result in the parent frame.
  SE2 operator*(const SE2& other) const {
    return {apply(other.position()), wrap_angle(heading + other.heading)};
  }
  SE2 inverse() const {
    Vec2 p = (-position()).rotated(-heading);
    return {p, wrap_angle(-heading)};
  }
  // `other` (parent frame) expressed in this pose's frame: inverse() * other.
  SE2 to_local(const SE2& other) const { return {to_local(other.position()), wrap_angle(other.heading - heading)}; }
};

}  // namespace sgdrive
