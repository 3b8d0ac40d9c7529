#include "geometry/polyline.h"

#include <algorithm>
#include <limits>

#include "common/error.h"

namespace sgdrive {

Polyline::Polyline(std::vector<Vec2> points) : points_(std::move(points)) {
  s_.resize(points_.size());
  for (size_t i = 0; i < points_.size(); ++i)
    s_[i] = i == 0 ? 0.0 : s_[i - 1] + distance(points_[i - 1], points_[i]);
}

size_t Polyline::segment_at(double s) const {
  if (points_.size() < 2) return 0;
  auto it = std::upper_bound(s_.begin(), s_.end(), s);
  size_t i = it == s_.begin() ? 0 : size_t(it - s_.begin()) - 1;
  return std::min(i, points_.size() - 2);
}

Vec2 Polyline::point_at(double s) const {
  require(!points_.empty(), "point_at on an empty polyline");
  if (points_.size() == 1) return points_[0];
  s = std::clamp(s, 0.0, length());
  size_t i = segment_at(s);
  double len = s_[i + 1] - s_[i];
  double t = len > 0 ? (s - s_[i]) / len : 0.0;
  return points_[i] + (points_[i + 1] - points_[i]) * t;
}

double Polyline::heading_at(double s) const {
  if (points_.size() < 2) return 0.0;
  size_t i = segment_at(std::clamp(s, 0.0, length()));
  // Skip zero-length segments (duplicated joint vertices) so the heading stays defined.
  size_t j = i;
  while (j + 1 < points_.size() && points_[j + 1] == points_[j]) ++j;
  if (j + 1 >= points_.size()) {
    j = i;
    while (j > 0 && points_[j + 1] == points_[j]) --j;
  }
  Vec2 d = points_[j + 1] - points_[j];
  return std::atan2(d.y, d.x);
}

PolylineProjection Polyline::project(Vec2 p) const {
  require(!points_.empty(), "project on an empty polyline");
  PolylineProjection best;
  best.distance = std::numeric_limits<double>::infinity();
  if (points_.size() == 1) {
    best.point = points_[0];
    best.distance = distance(p, points_[0]);
    return best;
  }
  for (size_t i = 0; i + 1 < points_.size(); ++i) {
    Vec2 a = points_[i], d = points_[i + 1] - a;
    double len2 = dot(d, d);
    double t = len2 > 0 ? std::clamp(dot(p - a, d) / len2, 0.0, 1.0) : 0.0;
    Vec2 q = a + d * t;
    double dist = distance(p, q);
    if (dist < best.distance) {
      best.distance = dist;
      best.point = q;
      best.segment = i;
      best.s = s_[i] + t * (s_[i + 1] - s_[i]);
      best.lateral = len2 > 0 ? cross(d, p - a) / std::sqrt(len2) : 0.0;
    }
  }
  return best;
}

Polyline Polyline::resampled(double step) const {
  require(step > 0, "resample step must be positive");
  std::vector<Vec2> out;
  for (double s = 0; s < length(); s += step) out.push_back(point_at(s));
  if (!points_.empty()) out.push_back(points_.back());
  return Polyline(std::move(out));
}

Polyline Polyline::slice(double s0, double s1) const {
  s0 = std::clamp(s0, 0.0, length());
  s1 = std::clamp(s1, s0, length());
  std::vector<Vec2> out{point_at(s0)};
  for (size_t i = 0; i < points_.size(); ++i)
    if (s_[i] > s0 && s_[i] < s1) out.push_back(points_[i]);
  out.push_back(point_at(s1));
  return Polyline(std::move(out));
}

Polyline Polyline::offset(double d) const {
  std::vector<Vec2> out;
  out.reserve(points_.size());
  for (size_t i = 0; i < points_.size(); ++i) {
    Vec2 prev = i > 0 ? (points_[i] - points_[i - 1]).normalized() : Vec2{};
    Vec2 next = i + 1 < points_.size() ? (points_[i + 1] - points_[i]).normalized() : Vec2{};
    Vec2 tangent = (prev + next).normalized();
    if (tangent.norm() == 0) tangent = next.norm() > 0 ? next : prev;
    // Keep the offset distance exact at corners: scale by 1 / cos(half the turn angle).
    double scale = 1.0;
    if (prev.norm() > 0 && next.norm() > 0) scale = 1.0 / std::max(0.2, dot(tangent, next));
    out.push_back(points_[i] + tangent.perp() * (d * scale));
  }
  return Polyline(std::move(out));
}

Polyline Polyline::reversed() const { return Polyline(std::vector<Vec2>(points_.rbegin(), points_.rend())); }

}  // namespace sgdrive
