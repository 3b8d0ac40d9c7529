// The GEOS-free point-in-polygon fast path of the drivable-area map (ray_crossing.h): hand-placed
// points on a concave ring, and agreement with GEOS itself on a many-vertex curved ring.
#include "metrics/ray_crossing.h"

#include <gtest/gtest.h>

#include <cmath>

#include "geometry/geos.h"
#include "metrics/drivable_area.h"

namespace sgdrive {
namespace {

using L = RingLocation;

// A U open to the top: x ∈ [0, 6], y ∈ [0, 4], the notch x ∈ (2, 4), y ∈ (1, 4] cut out.
Ring u_shape() { return {{0, 0}, {6, 0}, {6, 4}, {4, 4}, {4, 1}, {2, 1}, {2, 4}, {0, 4}}; }

TEST(RayCrossing, ConcaveRingByHand) {
  const IndexedRing ring(u_shape());
  EXPECT_EQ(ring.closed_ring().size(), 9u);  // closed like GEOS's shell
  EXPECT_EQ(ring.locate({1, 1}), L::interior);
  EXPECT_EQ(ring.locate({5, 3.5}), L::interior);
  EXPECT_EQ(ring.locate({3, 2}), L::exterior);   // in the notch: the ray crosses both arms
  EXPECT_EQ(ring.locate({3, 0.5}), L::interior); // below the notch
  EXPECT_EQ(ring.locate({-1, 2}), L::exterior);
  EXPECT_EQ(ring.locate({7, 2}), L::exterior);
  // The ray from (1, 1) and (3, 1) runs along the notch's horizontal floor and through its
  // vertices: each shared vertex counts once.
  EXPECT_EQ(ring.locate({3, 1}), L::boundary);   // on the horizontal floor
  EXPECT_EQ(ring.locate({4, 1}), L::boundary);   // a vertex
  EXPECT_EQ(ring.locate({6, 2}), L::boundary);   // on a vertical edge
  EXPECT_EQ(ring.locate({0, 0}), L::boundary);   // the first (and closing) vertex
  EXPECT_EQ(ring.locate({1, 4}), L::boundary);   // on the top edge
}

TEST(RayCrossing, PointOnASlantedEdgeIsLeftToGeos) {
  // (1.5, 0.5) lies exactly on the edge (0, 0)-(3, 1): the double determinant is 0, within its
  // error bound, so the filter cannot tell; GEOS then says "boundary", i.e. not contained.
  const Ring triangle = {{0, 0}, {3, 1}, {0, 2}};
  EXPECT_EQ(IndexedRing(triangle).locate({1.5, 0.5}), L::undecided);
  EXPECT_FALSE(Geometry::polygon(triangle).contains_point({1.5, 0.5}));
  EXPECT_EQ(IndexedRing(triangle).locate({1, 1}), L::interior);
  // A drivable-area polygon asks GEOS in that case, and only then.
  const DrivableAreaMap::Polygon lane{7, DrivableLayer::lane, IndexedRing(triangle)};
  EXPECT_FALSE(lane.contains({1.5, 0.5}));
  EXPECT_TRUE(lane.contains({1, 1}));
  EXPECT_FALSE(lane.contains({3, 1}));  // a vertex: the filter's own "boundary"
}

TEST(RayCrossing, AgreesWithGeosOnACurvedLane) {
  // A 90° bend of a 3.5 m lane around (600000, 4000000) (UTM-like magnitudes), 100 vertices per
  // side, and a grid of 2 500 points over its bounds, some of them exactly on vertices.
  const Vec2 c{600000, 4000000};
  Ring ring;
  const int n = 100;
  for (int i = 0; i <= n; ++i) {
    double a = M_PI / 2 * i / n;
    ring.push_back(c + Vec2(std::cos(a), std::sin(a)) * 20.0);
  }
  for (int i = n; i >= 0; --i) {
    double a = M_PI / 2 * i / n;
    ring.push_back(c + Vec2(std::cos(a), std::sin(a)) * 23.5);
  }
  const IndexedRing indexed(ring);
  const Geometry polygon = Geometry::polygon(ring);
  int interior = 0, decided = 0;
  for (int i = 0; i < 50; ++i)
    for (int j = 0; j < 50; ++j) {
      const Vec2 p = i == j ? ring[size_t(i) * 4] : c + Vec2(24.0 * i / 49, 24.0 * j / 49);
      const L location = indexed.locate(p);
      if (location == L::undecided) continue;
      ++decided;
      interior += location == L::interior;
      EXPECT_EQ(location == L::interior, polygon.contains_point(p)) << p.x << ", " << p.y;
      if (i == j) EXPECT_EQ(location, L::boundary);
    }
  EXPECT_GT(decided, 2400);
  EXPECT_GT(interior, 300);  // ≈ the bend's share of the square: π/4·(23.5² − 20²)/24² ≈ 0.21
}

}  // namespace
}  // namespace sgdrive
