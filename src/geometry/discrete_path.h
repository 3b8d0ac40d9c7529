// A path of poses (x, y, heading) as PDM-Closed holds its centerline and proposal paths
// (docs/reference/navsim.md §9, NAVSIM's `PDMPath`): poses are interpolated linearly in arc length
// between vertices, the heading included (unwrapped over the whole path first), so a pose between
// two vertices turns smoothly rather than taking its segment's direction.
#pragma once

#include <vector>

#include "geometry/polyline.h"
#include "geometry/se2.h"

namespace sgdrive {

class DiscretePath {
 public:
  DiscretePath() = default;
  // Vertices as given (duplicated vertices allowed: lane joints are kept twice).
  explicit DiscretePath(std::vector<SE2> states);

  const std::vector<SE2>& states() const { return states_; }
  const Polyline& line() const { return line_; }  // the vertices' positions
  size_t size() const { return states_.size(); }
  bool empty() const { return states_.empty(); }
  double length() const { return line_.length(); }

  // The pose at arc length s, clipped to [1e-5, length] as PDMPath clips it; heading in [−π, π].
  SE2 interpolate(double s) const;

  // The corridor's line from s0 to s1 (both clipped to [0, length]): the vertices whose arc length
  // lies in [s0, s1] when there are at least two, else the exact sub-line with interpolated ends
  // (Shapely's `substring`; a single point when s0 = s1).
  std::vector<Vec2> substring(double s0, double s1) const;

  // The copy shifted `offset` metres to the left (negative: right): every vertex moves along its
  // own heading + 90° and keeps its heading (NAVSIM's `parallel_discrete_path`; no miter joins).
  DiscretePath parallel(double offset) const;

 private:
  std::vector<SE2> states_;
  std::vector<double> unwrapped_;  // the headings, np.unwrap'ed
  Polyline line_;
};

// A polyline's vertices with nuPlan's discrete-path headings: each vertex takes the direction of
// the segment to its successor, the last one repeats the one before (a single vertex gets 0).
std::vector<SE2> discrete_states(const Polyline& line);

}  // namespace sgdrive
