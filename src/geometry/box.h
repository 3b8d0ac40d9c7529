// Oriented boxes: agent footprints and the ego vehicle (docs/reference/navsim.md §3.3 corner order).
#pragma once

#include <array>

#include "geometry/se2.h"

namespace sgdrive {

using Quad = std::array<Vec2, 4>;  // a four-vertex ring without its closing vertex

struct OrientedBox {
  SE2 center;          // box centre and heading
  double length = 0;   // along heading
  double width = 0;    // across

  // Corners in NAVSIM's order: front-left, rear-left, rear-right, front-right.
  Quad corners() const;
  // Closed test (boundary counts as inside).
  bool contains(Vec2 p) const;
  // Separating-axis test; touching counts as overlapping.
  bool overlaps(const OrientedBox& other) const;
};

}  // namespace sgdrive
