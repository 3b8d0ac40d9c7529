#include "geometry/convex_intersection.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/rng.h"
#include "geometry/box.h"
#include "geometry/geos.h"

namespace sgdrive {
namespace {

Quad square(double x0, double y0, double size) { return {{{x0, y0 + size}, {x0, y0}, {x0 + size, y0}, {x0 + size, y0 + size}}}; }

bool geos_intersects(const Quad& a, const Quad& b) {
  return Geometry::quad(a).intersects(Geometry::quad(b));
}

TEST(ConvexIntersection, HandCases) {
  EXPECT_EQ(separating_axes(square(0, 0, 1), square(2, 0, 1)), QuadOverlap::disjoint);
  EXPECT_EQ(separating_axes(square(0, 0, 1), square(0.5, 0.5, 1)), QuadOverlap::intersecting);
  EXPECT_EQ(separating_axes(square(0, 0, 1), square(0.2, 0.2, 0.5)), QuadOverlap::intersecting);  // inside
  // Sharing an edge or a corner: no gap and no overlap, too close to call; GEOS says they touch.
  EXPECT_EQ(separating_axes(square(0, 0, 1), square(1, 0, 1)), QuadOverlap::undecided);
  EXPECT_TRUE(quads_intersect(square(0, 0, 1), square(1, 0, 1)));
  EXPECT_TRUE(quads_intersect(square(0, 0, 1), square(1, 1, 1)));
  EXPECT_FALSE(quads_intersect(square(0, 0, 1), square(1.001, 0, 1)));
  // A square turned 45° off the corner (1, 1): the axis-aligned bounds overlap, the shapes do not
  // (|x − 2| + |y − 2| ≤ √2 misses the corner, 2 away in that norm), then do when 0.5 m closer.
  const Quad diamond = OrientedBox{SE2(2, 2, M_PI / 4), 2, 2}.corners();
  EXPECT_EQ(separating_axes(square(0, 0, 1), diamond), QuadOverlap::disjoint);
  EXPECT_EQ(separating_axes(square(0, 0, 1), OrientedBox{SE2(1.5, 1.5, M_PI / 4), 2, 2}.corners()),
            QuadOverlap::intersecting);
  // Degenerate (zero width) and non-convex quads are left to GEOS.
  const Quad flat = OrientedBox{SE2(0.5, 0.5, 0.3), 2, 0}.corners();
  EXPECT_EQ(separating_axes(square(0, 0, 1), flat), QuadOverlap::undecided);
  EXPECT_EQ(quads_intersect(square(0, 0, 1), flat), geos_intersects(square(0, 0, 1), flat));
  const Quad dart{{{0, 0}, {2, 1}, {0.5, 0.5}, {1, 2}}};
  EXPECT_EQ(separating_axes(dart, square(5, 5, 1)), QuadOverlap::undecided);
}

// Boxes of road-user sizes at UTM-like coordinates, placed anywhere near each other or at a
// chosen gap along one box's side (touching, a micrometre either way, a millimetre either way):
// every decision agrees with GEOS, and only near-contacts go undecided.
TEST(ConvexIntersection, AgreesWithGeos) {
  Rng rng(3);
  const Vec2 origin{664123.25, 3997456.5};
  int undecided = 0, disjoint = 0, intersecting = 0;
  const int kPairs = 20000;
  for (int i = 0; i < kPairs; ++i) {
    const OrientedBox a{SE2(origin + Vec2{rng.uniform(-50, 50), rng.uniform(-50, 50)}, rng.uniform(-M_PI, M_PI)),
                        rng.uniform(0.3, 15), rng.uniform(0.3, 3)};
    OrientedBox b{SE2(0, 0, rng.uniform(-M_PI, M_PI)), rng.uniform(0.3, 15), rng.uniform(0.3, 3)};
    if (i % 2 == 0) {
      b.center = SE2(a.center.position() + Vec2{rng.uniform(-12, 12), rng.uniform(-12, 12)}, b.center.heading);
    } else {  // b's rear edge parallel to a's front edge, at a set gap
      const double gaps[] = {0, 1e-6, -1e-6, 1e-3, -1e-3};
      const double gap = gaps[i / 2 % 5];
      b.center = SE2(a.center.apply({a.length / 2 + gap + b.length / 2, rng.uniform(-1, 1)}), a.center.heading);
    }
    const Quad qa = a.corners(), qb = b.corners();
    const bool truth = geos_intersects(qa, qb);
    const QuadOverlap fast = separating_axes(qa, qb);
    undecided += fast == QuadOverlap::undecided;
    disjoint += fast == QuadOverlap::disjoint;
    intersecting += fast == QuadOverlap::intersecting;
    if (fast != QuadOverlap::undecided) EXPECT_EQ(fast == QuadOverlap::intersecting, truth) << i;
    EXPECT_EQ(quads_intersect(qa, qb), truth) << i;
  }
  // The touching and micrometre placements (3 in 10 pairs) are the only ones too close to call.
  EXPECT_LE(undecided, kPairs * 3 / 10 + kPairs / 100);
  EXPECT_GT(disjoint, kPairs / 10);
  EXPECT_GT(intersecting, kPairs / 10);
}

// Bit for bit GEOS's distance, for boxes apart, touching and overlapping, at UTM-like and small
// coordinates.
TEST(ConvexIntersection, DistanceIsGeosToTheBit) {
  Rng rng(5);
  int apart = 0;
  for (int i = 0; i < 20000; ++i) {
    const Vec2 origin = i % 2 ? Vec2{664123.25, 3997456.5} : Vec2{0, 0};
    const OrientedBox a{SE2(origin + Vec2{rng.uniform(-5, 5), rng.uniform(-5, 5)}, rng.uniform(-M_PI, M_PI)),
                        rng.uniform(0.3, 15), rng.uniform(0.3, 3)};
    const OrientedBox b{SE2(a.center.position() + Vec2{rng.uniform(-25, 25), rng.uniform(-25, 25)},
                            i % 7 == 0 ? a.center.heading : rng.uniform(-M_PI, M_PI)),
                        rng.uniform(0.3, 15), rng.uniform(0.3, 3)};
    const Quad qa = a.corners(), qb = b.corners();
    const double geos = Geometry::quad(qa).distance(Geometry::quad(qb));
    EXPECT_EQ(quad_distance(qa, qb), geos) << i;
    apart += geos > 0;
  }
  EXPECT_GT(apart, 10000);
}

}  // namespace
}  // namespace sgdrive
