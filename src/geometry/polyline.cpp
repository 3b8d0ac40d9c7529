#include "geometry/polyline.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/error.h"
#include "geometry/geos_distance.h"

namespace sgdrive {
namespace {

// Below this many segments a scan costs no more than descending the tree.
constexpr size_t kMinSegmentsForTree = 16;
constexpr uint32_t kSegmentsPerLeaf = 8;

// Squared distance from p to an axis-aligned box (0 inside): a lower bound on the squared
// distance to any segment inside it. Squared, the tree's pruning needs no square roots.
double squared_distance_to_box(const Bounds& b, Vec2 p) {
  const double dx = std::max({b.min_x - p.x, 0.0, p.x - b.max_x});
  const double dy = std::max({b.min_y - p.y, 0.0, p.y - b.max_y});
  return dx * dx + dy * dy;
}

double squared(double v) { return v * v; }

}  // namespace

Polyline::Polyline(std::vector<Vec2> points) : points_(std::move(points)) {
  s_.resize(points_.size());
  bool finite = true;
  for (size_t i = 0; i < points_.size(); ++i) {
    s_[i] = i == 0 ? 0.0 : s_[i - 1] + distance(points_[i - 1], points_[i]);
    finite = finite && std::isfinite(points_[i].x) && std::isfinite(points_[i].y);
  }
  // Bounds of non-finite points prune nothing reliably: such polylines keep the scan.
  if (finite && points_.size() > kMinSegmentsForTree) {
    tree_.resize(1);
    build_tree(0, 0, uint32_t(points_.size() - 1));
  }
}

// Fills node `index` with segments [first, last), splitting at the middle: consecutive segments
// lie close together, so the halves' boxes are tight.
void Polyline::build_tree(uint32_t index, uint32_t first, uint32_t last) {
  tree_[index].first = first;
  tree_[index].last = last;
  if (last - first <= kSegmentsPerLeaf) {
    for (uint32_t i = first; i <= last; ++i) tree_[index].box.extend(points_[i]);
    return;
  }
  const uint32_t child = uint32_t(tree_.size());
  tree_.resize(child + 2);  // indices, not references: resize moves the nodes
  tree_[index].child = child;
  const uint32_t mid = first + (last - first) / 2;
  build_tree(child, first, mid);
  build_tree(child + 1, mid, last);
  tree_[index].box = tree_[child].box;
  tree_[index].box.extend(tree_[child + 1].box);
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

// Segment i's closest point to p replaces `best` if strictly closer, or equally close with a lower
// index: whatever order segments are visited in, the result is the scan's first minimum.
void Polyline::consider_segment(size_t i, Vec2 p, PolylineProjection& best) const {
  Vec2 a = points_[i], d = points_[i + 1] - a;
  double len2 = dot(d, d);
  double t = len2 > 0 ? std::clamp(dot(p - a, d) / len2, 0.0, 1.0) : 0.0;
  Vec2 q = a + d * t;
  double dist = distance(p, q);
  if (dist < best.distance || (dist == best.distance && i < best.segment)) {
    best.distance = dist;
    best.point = q;
    best.segment = i;
    best.s = s_[i] + t * (s_[i + 1] - s_[i]);
    best.lateral = len2 > 0 ? cross(d, p - a) / std::sqrt(len2) : 0.0;
  }
}

// Branch and bound, nearer child first. A node is skipped only when its box is farther than the
// best distance by more than `slack`, which covers the rounding of the computed closest point: a
// segment tying with the best is therefore never skipped.
void Polyline::search_tree(uint32_t index, Vec2 p, double slack, PolylineProjection& best) const {
  const SegmentNode& node = tree_[index];
  if (node.child == 0) {
    for (uint32_t i = node.first; i < node.last; ++i) consider_segment(i, p, best);
    return;
  }
  const double near_left = squared_distance_to_box(tree_[node.child].box, p);
  const double near_right = squared_distance_to_box(tree_[node.child + 1].box, p);
  const uint32_t first = near_left <= near_right ? node.child : node.child + 1;
  const uint32_t second = first == node.child ? node.child + 1 : node.child;
  const double first_bound = std::min(near_left, near_right), second_bound = std::max(near_left, near_right);
  // box distance − slack ≤ best ⇔ box distance² ≤ (best + slack)², both sides non-negative.
  if (first_bound <= squared(best.distance + slack)) search_tree(first, p, slack, best);
  if (second_bound <= squared(best.distance + slack)) search_tree(second, p, slack, best);
}

// Rounding of a distance to a segment is a few ulps of the coordinates' magnitude; 1e-9 relative
// is ~10^6 ulps, so pruning the tree's boxes by this much more only costs a few extra segment tests.
double Polyline::rounding_slack(Vec2 p) const {
  const Bounds& box = tree_[0].box;
  const double magnitude = std::max({std::abs(box.min_x), std::abs(box.max_x), std::abs(box.min_y),
                                     std::abs(box.max_y), std::abs(p.x), std::abs(p.y)});
  return 1e-9 * (1 + magnitude);
}

PolylineProjection Polyline::project(Vec2 p) const {
  // A non-finite query matches no segment in the scan either: fall through to it.
  if (tree_.empty() || !std::isfinite(p.x) || !std::isfinite(p.y)) return project_by_scan(p);
  PolylineProjection best;
  best.distance = std::numeric_limits<double>::infinity();
  search_tree(0, p, rounding_slack(p), best);
  return best;
}

bool Polyline::segment_within(size_t i, Vec2 p, double radius) const {
  return geos_point_to_segment(p, points_[i], points_[i + 1]) <= radius;
}

// Depth first, stopping at the first segment within `radius`; a node is skipped when its box is
// farther than `bound` (the radius plus the rounding slack).
bool Polyline::any_within(uint32_t index, Vec2 p, double bound, double radius) const {
  const SegmentNode& node = tree_[index];
  if (squared_distance_to_box(node.box, p) > squared(bound)) return false;
  if (node.child == 0) {
    for (uint32_t i = node.first; i < node.last; ++i)
      if (segment_within(i, p, radius)) return true;
    return false;
  }
  return any_within(node.child, p, bound, radius) || any_within(node.child + 1, p, bound, radius);
}

bool Polyline::within(Vec2 p, double radius) const {
  require(!points_.empty(), "within on an empty polyline");
  if (points_.size() == 1) return geos_point_to_segment(p, points_[0], points_[0]) <= radius;
  if (!tree_.empty() && std::isfinite(p.x) && std::isfinite(p.y))
    return any_within(0, p, radius + rounding_slack(p), radius);
  for (size_t i = 0; i + 1 < points_.size(); ++i)
    if (segment_within(i, p, radius)) return true;
  return false;
}

PolylineProjection Polyline::project_by_scan(Vec2 p) const {
  require(!points_.empty(), "project on an empty polyline");
  PolylineProjection best;
  best.distance = std::numeric_limits<double>::infinity();
  if (points_.size() == 1) {
    best.point = points_[0];
    best.distance = distance(p, points_[0]);
    return best;
  }
  for (size_t i = 0; i + 1 < points_.size(); ++i) consider_segment(i, p, best);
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
