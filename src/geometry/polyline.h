// Open polylines parameterised by arc length: lane baselines, routes, centerlines.
#pragma once

#include <cstdint>
#include <vector>

#include "geometry/polygon.h"
#include "geometry/se2.h"

namespace sgdrive {

struct PolylineProjection {
  double s = 0;        // arc length of the closest point
  double distance = 0; // Euclidean distance to it
  double lateral = 0;  // signed offset, > 0 left of the direction of travel
  size_t segment = 0;  // index i of the segment [i, i+1] holding the closest point
  Vec2 point;
};

class Polyline {
 public:
  Polyline() = default;
  explicit Polyline(std::vector<Vec2> points);

  const std::vector<Vec2>& points() const { return points_; }
  const std::vector<double>& arc_lengths() const { return s_; }  // cumulative, s_[0] = 0
  size_t size() const { return points_.size(); }
  bool empty() const { return points_.empty(); }
  double length() const { return s_.empty() ? 0.0 : s_.back(); }
  const Vec2& front() const { return points_.front(); }
  const Vec2& back() const { return points_.back(); }

  // Point / heading / pose at arc length s, clamped to [0, length].
  Vec2 point_at(double s) const;
  double heading_at(double s) const;  // direction of the segment holding s
  SE2 pose_at(double s) const { return {point_at(s), heading_at(s)}; }

  // The closest point over all segments; on equal distances the lowest segment index wins (the
  // first minimum of a scan from the start). Long polylines answer through a bounding-box tree
  // over their segments, with results identical to project_by_scan.
  PolylineProjection project(Vec2 p) const;
  PolylineProjection project_by_scan(Vec2 p) const;  // the plain linear scan, for reference
  // Whether p is within `radius` of the polyline, the distance computed as GEOS computes a point's
  // distance to a linestring (Shapely's point.distance(line), docs/reference/navsim.md §6 LK): a query that stops
  // at the first segment near enough.
  bool within(Vec2 p, double radius) const;

  // Points every `step` metres (plus the end point).
  Polyline resampled(double step) const;
  // Sub-polyline between two arc lengths.
  Polyline slice(double s0, double s1) const;
  // Shifted by `offset` metres to the left (negative: right), along each vertex's averaged normal.
  Polyline offset(double offset) const;
  Polyline reversed() const;

 private:
  // A node of the segment tree: the bounds of segments [first, last); a leaf when child == 0,
  // else its children are nodes child and child + 1.
  struct SegmentNode {
    Bounds box;
    uint32_t first = 0, last = 0, child = 0;
  };

  size_t segment_at(double s) const;
  void consider_segment(size_t i, Vec2 p, PolylineProjection& best) const;
  void build_tree(uint32_t index, uint32_t first, uint32_t last);
  void search_tree(uint32_t node, Vec2 p, double slack, PolylineProjection& best) const;
  double rounding_slack(Vec2 p) const;
  bool segment_within(size_t i, Vec2 p, double radius) const;
  bool any_within(uint32_t node, Vec2 p, double bound, double radius) const;

  std::vector<Vec2> points_;
  std::vector<double> s_;
  std::vector<SegmentNode> tree_;  // empty: short or non-finite polyline, project() scans
};

}  // namespace sgdrive
