// Paths through the lane graph for everything that drives (NPC vehicles, cyclists, the ego
// expert): a growing chain of lanes and lane connectors with one arc-length parameter, and a
// lateral-offset profile along it (lane changes, nudges, the cyclists' kerb offset).
#pragma once

#include <unordered_map>
#include <vector>

#include "common/rng.h"
#include "geometry/polyline.h"
#include "scene/map.h"
#include "scene/route.h"

namespace sgdrive {

// The lane graph with the nodes from which driving can go on forever (dead ends pruned), so
// that random routes never run into a lane without successors.
class LaneGraph {
 public:
  explicit LaneGraph(const Map& map);

  const Map& map() const { return map_; }
  const Polyline& baseline(LaneGraphNode n) const;
  double speed_limit(LaneGraphNode n) const;  // 0 = unknown
  MapId block(LaneGraphNode n) const;         // roadblock or roadblock connector id
  bool live(LaneGraphNode n) const;
  // Live successors, U-turns excluded.
  std::vector<LaneGraphNode> successors(LaneGraphNode n) const;
  // Live lanes of the map (lanes only, no connectors), in map order.
  const std::vector<MapId>& live_lanes() const { return live_lanes_; }

 private:
  const Map& map_;
  std::unordered_map<MapId, bool> live_lane_, live_connector_;
  std::vector<MapId> live_lanes_;
};

struct PathElement {
  LaneGraphNode node;
  double s0 = 0, s1 = 0;  // arc-length span on the path
};

// A chain of lane-graph nodes; arc length 0 is the start of the first element.
class LanePath {
 public:
  LanePath() = default;
  LanePath(const LaneGraph& graph, LaneGraphNode first);

  const std::vector<PathElement>& elements() const { return elements_; }
  const Polyline& line() const { return line_; }
  const LaneGraph& graph() const { return *graph_; }
  double length() const { return line_.length(); }
  const PathElement& back() const { return elements_.back(); }
  size_t element_index(double s) const;  // element holding s (clamped)
  const PathElement& element_at(double s) const { return elements_[element_index(s)]; }

  // Cyclists: random extensions prefer connectors into rightmost lanes.
  void set_keep_right(bool keep_right) { keep_right_ = keep_right; }
  void append(LaneGraphNode next);
  // Appends one random live successor of the last element (straight movements weigh
  // `straight_weight`, turns 1); false at a dead end.
  bool append_random(Rng& rng, double straight_weight = 2.0);
  // Appends random successors until the path reaches `min_length`.
  void extend_randomly(Rng& rng, double min_length, double straight_weight = 2.0);
  // Drops leading elements that end before `s`; returns the arc length removed (subtract it
  // from every arc length held on this path).
  double trim_before(double s);

  Vec2 point_at(double s) const { return line_.point_at(s); }
  // Closest point to p among the segments overlapping the arc-length window [s_lo, s_hi].
  PolylineProjection project_near(Vec2 p, double s_lo, double s_hi) const;
  // Heading of the chord over +-1 m (smooth across baseline vertices), tabulated every metre
  // and interpolated.
  double heading_at(double s) const;
  // Signed curvature from the heading change over +-2 m.
  double curvature_at(double s) const;
  // Points every `step` metres from s0 to s1 (both included), walking the line once.
  void sample(double s0, double s1, double step, std::vector<double>& s_out, std::vector<Vec2>& p_out) const;
  double speed_limit_at(double s) const;

 private:
  void rebuild_line();
  double unwrapped_heading(double s) const;

  const LaneGraph* graph_ = nullptr;
  bool keep_right_ = false;
  std::vector<PathElement> elements_;
  Polyline line_;
  std::vector<double> heading_table_;  // unwrapped, at s = 0, 1, 2, ... m
};

// Lateral offset (metres, left positive) along a path as a function of arc length: knots joined
// by smoothstep ramps, so position and slope stay continuous; constant before the first knot and
// after the last.
struct LateralKnot {
  double s = 0, offset = 0;
};

class LateralProfile {
 public:
  explicit LateralProfile(double offset = 0) : knots_{{0, offset}} {}

  double offset_at(double s) const;
  double slope_at(double s) const;       // d offset / ds
  double curvature_at(double s) const;   // d2 offset / ds2
  void plan(std::vector<LateralKnot> knots);  // knots sorted by s, at least one
  void shift(double ds);                 // after LanePath::trim_before
  bool settled(double s) const { return s >= knots_.back().s; }

 private:
  std::vector<LateralKnot> knots_;
};

}  // namespace sgdrive
