// What drivers perceive: every actor's box at the current step in a uniform grid, and the
// corridor query that finds what lies in a driver's swept path ahead (leaders, pedestrians,
// static objects, the ego) without an all-pairs scan.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "geometry/box.h"
#include "geometry/polygon.h"
#include "scene/frame.h"
#include "simworld/traffic_path.h"

namespace sgdrive {

struct Body {
  OrientedBox box;
  Vec2 velocity;
  AgentClass cls = AgentClass::vehicle;
  bool is_static = false;  // never moves (parked vehicles, cones, ...)
  int owner = -1;          // the driver it belongs to (>= 0), or -1
  // Drivers extrapolate pedestrians and cyclists along their velocity; a pedestrian on a walkway
  // stays on it (it checks the traffic before stepping off), so it is taken where it is.
  bool extrapolate = true;
};

// A dense uniform grid over the map's area (bodies beyond it fall into the border cells).
class BodyGrid {
 public:
  explicit BodyGrid(const Bounds& area, double cell_size = 8.0);
  void build(const std::vector<Body>& bodies);
  // Appends the indices of the bodies whose bounding box may meet `area` (duplicates possible).
  void query(const Bounds& area, std::vector<int>& out) const;
  // Bodies' unit heading vectors, cached by build().
  const std::vector<Vec2>& axes() const { return axes_; }

 private:
  int column(double x) const;
  int row(double y) const;
  Bounds area_;
  double cell_;
  int columns_ = 1, rows_ = 1;
  std::vector<std::vector<int>> cells_;
  std::vector<Vec2> axes_;
};

// A body found in a corridor, in the path's coordinates.
struct CorridorHit {
  int body = -1;
  double s_rear = 0, s_front = 0;  // extent along the path
  double lat_lo = 0, lat_hi = 0;   // extent across the path (left positive), prediction included
  double speed = 0;                // velocity along the path direction
  bool grazing = false;            // reaches only into the clearance margin of the band
};

struct Corridor {
  const LanePath* path = nullptr;
  const LateralProfile* lateral = nullptr;  // band centre along the path
  double s_lo = 0, s_hi = 0;                // arc-length window
  double half_width = 1;                    // band half width (body half width + margin)
  double margin = 0;                        // the clearance part of half_width
  int self = -1;                            // owner whose bodies are skipped
  // Pedestrians and cyclists are swept across the path by their lateral velocity until the
  // driver (moving at `speed` from the start of the window) would reach them, plus a second, so a
  // driver brakes for someone who will be in its way when it gets there.
  double speed = 0;
};

// Bodies overlapping the corridor band anywhere in its window.
std::vector<CorridorHit> corridor_hits(const Corridor& corridor, const std::vector<Body>& bodies, const BodyGrid& grid);

// The hit with the smallest s_rear among those reaching beyond `s_front` (the driver's front
// bumper); gap = s_rear - s_front clamped at 0. No hit: gap = +inf.
struct Leader {
  double gap = std::numeric_limits<double>::infinity();
  double speed = 0;
  int body = -1;
  double s_rear = std::numeric_limits<double>::infinity();
  bool grazing = false;
};
Leader nearest_ahead(const std::vector<CorridorHit>& hits, double s_front);

}  // namespace sgdrive
