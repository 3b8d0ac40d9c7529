// Internal to the town generator: the abstract road network (junctions, roads, their reference
// lines and lane counts) from which town.cpp builds the map layers.
#pragma once

#include <optional>
#include <vector>

#include "common/rng.h"
#include "geometry/polyline.h"
#include "simworld/town.h"

namespace sgdrive {

// One road end at a junction.
struct TownArm {
  int road = -1;
  bool at_road_start = false;  // the road's reference line starts here (else it ends here)
  double angle = 0;            // outward direction from the junction centre, radians
};

struct TownNode {
  Vec2 center;
  double mouth_distance = 0;   // roads end this far from the centre
  std::vector<TownArm> arms;   // in order east, north, west, south (absent ones skipped)
};

struct TownRoad {
  int start_node = -1, end_node = -1;
  // Forward = along the reference line. One-way roads always run forward (lanes_backward = 0).
  int lanes_forward = 1, lanes_backward = 1;
  double lane_width = 3.5;
  double speed_limit = 10;
  // Centre line of the road surface, mouth to mouth, sampled every <= 1 m; it starts and ends
  // with a straight stub of TownLayout::stub_length.
  Polyline reference;

  int lanes() const { return lanes_forward + lanes_backward; }
  double half_width() const { return 0.5 * lane_width * lanes(); }
};

struct TownLayout {
  std::vector<TownNode> nodes;
  std::vector<TownRoad> roads;
  double stub_length = 0;
};

// A random permutation of 0..n-1 (Fisher-Yates on rng).
std::vector<size_t> shuffled_indices(size_t n, Rng& rng);

// Strongly connected component of every vertex (ids 0..size-1) of the graph `successors`
// (Tarjan); component ids run from 0.
std::vector<int> strongly_connected_components(const std::vector<std::vector<int>>& successors);
// True when every vertex reaches every other.
bool strongly_connected(const std::vector<std::vector<int>>& successors);

// The polyline without interior vertices closer than min_gap to their predecessor or to the end:
// offsetting a curve across a tiny segment folds the offset line back on itself.
Polyline without_short_segments(const Polyline& line, double min_gap);

// Straight length at each road end: room for the crosswalk and the stop lines before the arcs.
double road_stub_length(const TownConfig& config);

// nullopt when this draw breaks a rule (a curve sharper than road_min_radius); the caller
// retries with another seed.
std::optional<TownLayout> lay_out_town(const TownConfig& config, Rng& rng);

}  // namespace sgdrive
