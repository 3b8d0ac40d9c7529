#include "metrics/ray_crossing.h"

#include <algorithm>
#include <cmath>

namespace sgdrive {
namespace {

constexpr int kUndecided = 2;

// The sign of the orientation determinant of (a, b, c): 1 counter-clockwise, -1 clockwise, 0
// collinear, or kUndecided. The filter of GEOS's CGAlgorithmsDD::orientationIndex: the sign of
// the double determinant is certain when both products have opposite signs (or one is exactly 0),
// or when the determinant exceeds its rounding error bound 1e-15·(|left| + |right|).
int orientation(Vec2 a, Vec2 b, Vec2 c) {
  constexpr double kSafeEpsilon = 1e-15;  // GEOS's DP_SAFE_EPSILON
  const double left = (a.x - c.x) * (b.y - c.y);
  const double right = (a.y - c.y) * (b.x - c.x);
  const double det = left - right;
  auto sign = [](double v) { return v > 0 ? 1 : v < 0 ? -1 : 0; };
  double sum = 0;
  if (left > 0) {
    if (right <= 0) return sign(det);
    sum = left + right;
  } else if (left < 0) {
    if (right >= 0) return sign(det);
    sum = -left - right;
  } else {
    return sign(det);
  }
  const double bound = kSafeEpsilon * sum;
  return det >= bound || -det >= bound ? sign(det) : kUndecided;
}

}  // namespace

IndexedRing::IndexedRing(const Ring& ring) : ring_(ring) {
  if (!ring_.empty() && !(ring_.front() == ring_.back())) ring_.push_back(ring_.front());
  bounds_ = bounds_of(ring_);
  const size_t edges = ring_.size() > 1 ? ring_.size() - 1 : 0;
  const size_t buckets = std::max<size_t>(1, edges);
  const double height = bounds_.max_y - bounds_.min_y;
  buckets_per_metre_ = height > 0 ? double(buckets) / height : 0;
  // Two passes over the edges: count per bucket, then fill — one flat array, not one per bucket.
  std::vector<std::pair<size_t, size_t>> spans(edges);
  bucket_start_.assign(buckets + 1, 0);
  for (size_t i = 0; i < edges; ++i) {
    const auto [low, high] = std::minmax(ring_[i].y, ring_[i + 1].y);
    spans[i] = {bucket(low), bucket(high)};
    for (size_t b = spans[i].first; b <= spans[i].second; ++b) ++bucket_start_[b + 1];
  }
  for (size_t b = 0; b < buckets; ++b) bucket_start_[b + 1] += bucket_start_[b];
  bucket_edges_.resize(bucket_start_.back());
  std::vector<uint32_t> filled(bucket_start_.begin(), bucket_start_.end() - 1);
  for (size_t i = 0; i < edges; ++i)
    for (size_t b = spans[i].first; b <= spans[i].second; ++b) bucket_edges_[filled[b]++] = uint32_t(i);
}

// Monotone in y, so an edge is listed in the bucket of every y within its range. Clamped first,
// then truncated: the same as flooring, without a call into libm.
size_t IndexedRing::bucket(double y) const {
  if (!(buckets_per_metre_ > 0)) return 0;
  const double b = (y - bounds_.min_y) * buckets_per_metre_;
  return size_t(std::clamp(b, 0.0, double(bucket_start_.size() - 2)));
}

RingLocation IndexedRing::locate_within_bounds(Vec2 p) const {
  int crossings = 0;
  const size_t b = bucket(p.y);
  for (uint32_t k = bucket_start_[b]; k < bucket_start_[b + 1]; ++k) {
    const uint32_t i = bucket_edges_[k];
    const Vec2 a = ring_[i], b = ring_[i + 1];
    if (a.x < p.x && b.x < p.x) continue;  // the edge lies left of the ray
    if (p == b) return RingLocation::boundary;
    if (a.y == p.y && b.y == p.y) {  // horizontal: on it or not counted
      if (p.x >= std::min(a.x, b.x) && p.x <= std::max(a.x, b.x)) return RingLocation::boundary;
      continue;
    }
    // An upward edge counts its start, a downward edge its end, so shared vertices count once.
    if ((a.y > p.y && b.y <= p.y) || (b.y > p.y && a.y <= p.y)) {
      int side = orientation(a, b, p);
      if (side == kUndecided) return RingLocation::undecided;
      if (side == 0) return RingLocation::boundary;
      if (b.y < a.y) side = -side;  // re-orient the edge upwards
      if (side > 0) ++crossings;    // p left of the upward edge: the ray crosses it
    }
  }
  return crossings % 2 == 1 ? RingLocation::interior : RingLocation::exterior;
}

}  // namespace sgdrive
