#include "geometry/geos.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <thread>

#include "common/error.h"
#include "common/rng.h"

namespace sgdrive {
namespace {

Geometry square(double x0, double y0, double x1, double y1) {
  return Geometry::polygon({{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}});
}

// The triangle (0,0), (4,0), (0,4): not an axis-aligned rectangle, so prepared predicates take
// GEOS's indexed path rather than its rectangle shortcut.
Geometry triangle() { return Geometry::polygon({{0, 0}, {4, 0}, {0, 4}}); }

TEST(Geos, PredicatesOnSquares) {
  Geometry a = square(0, 0, 2, 2);
  Geometry overlapping = square(1, 1, 3, 3);
  Geometry touching = square(2, 0, 4, 2);      // shares the edge x = 2
  Geometry corner = square(2, 2, 3, 3);        // shares the vertex (2, 2)
  Geometry far = square(5, 5, 6, 6);
  Geometry inner = square(0.5, 0.5, 1.5, 1.5);
  Geometry left_half = square(0, 0, 1, 2);     // inside, sharing three edges

  EXPECT_TRUE(a.intersects(overlapping));
  EXPECT_TRUE(a.intersects(touching));
  EXPECT_TRUE(a.intersects(corner));
  EXPECT_FALSE(a.intersects(far));
  EXPECT_TRUE(a.touches(touching));
  EXPECT_TRUE(a.touches(corner));
  EXPECT_FALSE(a.touches(overlapping));
  EXPECT_TRUE(a.contains(inner));
  EXPECT_TRUE(inner.within(a));
  EXPECT_FALSE(a.within(inner));
  EXPECT_FALSE(a.contains(overlapping));
  EXPECT_TRUE(a.contains(left_half));  // boundary contact is allowed once interiors meet
  EXPECT_TRUE(a.covers(left_half));
  EXPECT_FALSE(a.contains(touching));
}

TEST(Geos, ContainsPointIsStrictInterior) {
  Geometry a = square(0, 0, 2, 2);
  EXPECT_TRUE(a.contains_point({1, 1}));
  EXPECT_FALSE(a.contains_point({0, 1}));   // on an edge
  EXPECT_FALSE(a.contains_point({2, 2}));   // on a vertex
  EXPECT_FALSE(a.contains_point({3, 1}));
  EXPECT_TRUE(a.covers(Geometry::point({0, 1})));  // covers, unlike contains, takes the boundary
  EXPECT_TRUE(a.intersects(Geometry::point({0, 1})));

  Geometry t = triangle();
  EXPECT_TRUE(t.contains_point({1, 1}));
  EXPECT_FALSE(t.contains_point({2, 2}));   // on the hypotenuse x + y = 4
  EXPECT_FALSE(t.contains_point({0, 2}));
  EXPECT_FALSE(t.contains_point({3, 3}));
}

TEST(Geos, PreparedMatchesPlainPredicates) {
  for (bool use_triangle : {false, true}) {
    Geometry plain = use_triangle ? triangle() : square(0, 0, 4, 4);
    PreparedGeometry prepared(plain.clone());
    const Vec2 points[] = {{1, 1}, {2, 2}, {0, 2}, {4, 4}, {3, 3}, {-1, 1}, {0.5, 3.2}};
    for (Vec2 p : points) EXPECT_EQ(prepared.contains_point(p), plain.contains_point(p)) << p.x << "," << p.y;
    Geometry others[] = {square(4, 0, 5, 1), square(1, 1, 1.5, 1.5), square(3, 3, 6, 6), square(7, 7, 8, 8),
                         Geometry::linestring({{-1, 2}, {5, 2}})};
    for (const Geometry& o : others) {
      EXPECT_EQ(prepared.intersects(o), plain.intersects(o));
      EXPECT_EQ(prepared.contains(o), plain.contains(o));
      EXPECT_EQ(prepared.covers(o), plain.covers(o));
    }
  }
  PreparedGeometry t(triangle());
  EXPECT_FALSE(t.contains_point({2, 2}));  // boundary: strict, as the plain predicate
  EXPECT_TRUE(t.contains_point({1, 2}));
  EXPECT_TRUE(t.intersects(square(4, 0, 5, 1)));  // touches at the vertex (4, 0)
}

TEST(Geos, Measures) {
  Geometry a = square(0, 0, 2, 2);
  EXPECT_DOUBLE_EQ(a.area(), 4.0);
  EXPECT_DOUBLE_EQ(a.length(), 8.0);
  EXPECT_DOUBLE_EQ(Geometry::linestring({{0, 0}, {3, 4}}).length(), 5.0);
  // Nearest points (2, 2) and (5, 5).
  EXPECT_NEAR(a.distance(square(5, 5, 6, 6)), 3 * std::sqrt(2.0), 1e-12);
  EXPECT_DOUBLE_EQ(a.distance(square(5, 0, 6, 1)), 3.0);
  EXPECT_DOUBLE_EQ(a.distance(square(1, 1, 3, 3)), 0.0);
  EXPECT_DOUBLE_EQ(a.distance(Geometry::point({1, 5})), 3.0);

  Vec2 c = triangle().centroid();  // mean of the vertices
  EXPECT_NEAR(c.x, 4.0 / 3, 1e-12);
  EXPECT_NEAR(c.y, 4.0 / 3, 1e-12);
  Bounds b = triangle().bounds();
  EXPECT_EQ(b.min_x, 0);
  EXPECT_EQ(b.min_y, 0);
  EXPECT_EQ(b.max_x, 4);
  EXPECT_EQ(b.max_y, 4);
}

TEST(Geos, BufferOfASegment) {
  Geometry segment = Geometry::linestring({{0, 0}, {4, 0}});
  // Square caps extend the 4 x 2 band by 1 m at each end: [-1, 5] x [-1, 1].
  EXPECT_NEAR(segment.buffer(1.0, CapStyle::square).area(), 12.0, 1e-9);
  EXPECT_NEAR(segment.buffer(1.0, CapStyle::flat).area(), 8.0, 1e-9);
  // Round caps with 8 segments per quarter circle: the two half discs form a regular 32-gon
  // inscribed in the unit circle, area 32/2 * sin(2 pi / 32).
  EXPECT_NEAR(segment.buffer(1.0, CapStyle::round, 8).area(), 8.0 + 16 * std::sin(M_PI / 16), 1e-9);
  Bounds b = segment.buffer(1.0, CapStyle::square).bounds();
  EXPECT_NEAR(b.min_x, -1, 1e-12);
  EXPECT_NEAR(b.max_x, 5, 1e-12);
  EXPECT_NEAR(b.max_y, 1, 1e-12);
}

TEST(Geos, Overlay) {
  Geometry a = square(0, 0, 2, 2), b = square(1, 1, 3, 3);
  EXPECT_NEAR(a.intersection(b).area(), 1.0, 1e-12);
  EXPECT_NEAR(a.union_with(b).area(), 7.0, 1e-12);
  EXPECT_NEAR(a.difference(b).area(), 3.0, 1e-12);
  EXPECT_TRUE(a.intersection(square(5, 5, 6, 6)).is_empty());

  std::vector<Geometry> parts;
  parts.push_back(square(0, 0, 2, 2));
  parts.push_back(square(2, 0, 4, 2));
  Geometry merged = Geometry::union_all(std::move(parts));
  EXPECT_EQ(merged.type(), "Polygon");
  EXPECT_NEAR(merged.area(), 8.0, 1e-12);

  std::vector<Geometry> separate;
  separate.push_back(square(0, 0, 1, 1));
  separate.push_back(Geometry::point({5, 5}));
  Geometry collection = Geometry::collection(std::move(separate));
  EXPECT_EQ(collection.type(), "GeometryCollection");
  EXPECT_EQ(collection.rings().size(), 1u);  // the point has no ring
}

TEST(Geos, BoxPolygonFollowsNavsimCornerOrder) {
  OrientedBox box{SE2(1, 2, 0), 4, 2};
  Geometry g = Geometry::from_box(box);
  EXPECT_NEAR(g.area(), 8.0, 1e-12);
  EXPECT_TRUE(g.contains_point({1, 2}));
  EXPECT_FALSE(g.contains_point({3, 3}));  // the front-left corner
  std::vector<PolygonRings> rings = g.rings();
  ASSERT_EQ(rings.size(), 1u);
  const Ring expected = {{3, 3}, {-1, 3}, {-1, 1}, {3, 1}};  // FL, RL, RR, FR
  ASSERT_EQ(rings[0].exterior.size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(rings[0].exterior[i].x, expected[i].x, 1e-12);
    EXPECT_NEAR(rings[0].exterior[i].y, expected[i].y, 1e-12);
  }
}

TEST(Geos, PolygonWithHole) {
  Geometry g = Geometry::polygon({{0, 0}, {4, 0}, {4, 4}, {0, 4}}, {{{1, 1}, {1, 2}, {2, 2}, {2, 1}}});
  EXPECT_NEAR(g.area(), 15.0, 1e-12);
  EXPECT_FALSE(g.contains_point({1.5, 1.5}));
  EXPECT_TRUE(g.contains_point({3, 3}));
  std::vector<PolygonRings> rings = g.rings();
  ASSERT_EQ(rings.size(), 1u);
  EXPECT_EQ(rings[0].exterior.size(), 4u);
  ASSERT_EQ(rings[0].holes.size(), 1u);
  EXPECT_EQ(rings[0].holes[0].size(), 4u);
}

TEST(Geos, MakeValidSplitsABowtie) {
  // Self-intersecting at (1, 1): two triangles of area 1 each.
  Geometry bowtie = Geometry::polygon({{0, 0}, {2, 2}, {2, 0}, {0, 2}});
  EXPECT_FALSE(bowtie.is_valid());
  EXPECT_NE(bowtie.invalid_reason().find("Self-intersection"), std::string::npos);
  Geometry fixed = bowtie.make_valid();
  EXPECT_TRUE(fixed.is_valid());
  EXPECT_EQ(fixed.type(), "MultiPolygon");
  EXPECT_NEAR(fixed.area(), 2.0, 1e-12);
  EXPECT_EQ(fixed.rings().size(), 2u);
}

TEST(Geos, BadInputThrowsError) {
  EXPECT_THROW(Geometry::polygon({{0, 0}, {1, 0}}), Error);
  EXPECT_THROW(Geometry::linestring({{0, 0}}), Error);
  try {
    Geometry::polygon({{0, 0}, {NAN, 1}, {1, 1}});
    FAIL() << "no error for a NaN vertex";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not finite"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Geometry::polygon({{0, 0}, {1, 1}, {0, 0}}), Error);  // closed: 2 distinct vertices
  // Overlay on an invalid input: GEOS raises, and its message comes through.
  Geometry bowtie = Geometry::polygon({{0, 0}, {2, 2}, {2, 0}, {0, 2}});
  try {
    bowtie.intersection(square(0.5, 0, 3, 3));
    FAIL() << "no error for an overlay on an invalid polygon";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("Self-intersection"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Geometry().area(), Error);
  EXPECT_THROW(square(0, 0, 1, 1).intersection(square(2, 2, 3, 3)).centroid(), Error);
  EXPECT_THROW(Geometry::rectangle(Bounds{}), Error);
}

// ---- STRtree -------------------------------------------------------------------------------

struct RandomBoxes {
  std::vector<Bounds> boxes;
  std::vector<Bounds> windows;
};

RandomBoxes random_boxes(uint64_t seed) {
  Rng rng(seed);
  RandomBoxes r;
  auto random_bounds = [&](double max_size) {
    Bounds b;
    double x = rng.uniform(0, 100), y = rng.uniform(0, 100);
    b.extend(Vec2{x, y});
    b.extend(Vec2{x + rng.uniform(0, max_size), y + rng.uniform(0, max_size)});
    return b;
  };
  for (int i = 0; i < 200; ++i) r.boxes.push_back(random_bounds(8));
  for (int i = 0; i < 60; ++i) r.windows.push_back(random_bounds(20));
  return r;
}

std::vector<size_t> brute_force(const std::vector<Bounds>& boxes, const Bounds& window) {
  std::vector<size_t> ids;
  for (size_t i = 0; i < boxes.size(); ++i)
    if (boxes[i].intersects(window)) ids.push_back(i);
  return ids;
}

double distance_to_bounds(const Bounds& b, Vec2 p) {
  double dx = std::max({b.min_x - p.x, 0.0, p.x - b.max_x});
  double dy = std::max({b.min_y - p.y, 0.0, p.y - b.max_y});
  return std::hypot(dx, dy);
}

TEST(STRtree, QueryMatchesBruteForce) {
  RandomBoxes r = random_boxes(7);
  STRtree tree;
  for (size_t i = 0; i < r.boxes.size(); ++i) tree.insert(r.boxes[i], i);
  EXPECT_EQ(tree.size(), r.boxes.size());
  size_t hits = 0;
  for (const Bounds& w : r.windows) {
    std::vector<size_t> expected = brute_force(r.boxes, w);
    hits += expected.size();
    EXPECT_EQ(tree.query(w), expected);
  }
  EXPECT_GT(hits, 50u);  // the windows do find boxes
  EXPECT_TRUE(tree.query(Bounds{}).empty());
}

TEST(STRtree, TouchingCountsAndIdsAreUniqueSorted) {
  STRtree tree(2);
  tree.insert(Bounds{0, 0, 1, 1}, 9);
  tree.insert(Geometry::polygon({{5, 5}, {6, 5}, {6, 6}}), 3);
  tree.insert(Bounds{0.5, 0.5, 2, 2}, 3);  // a second item with id 3
  tree.insert(Bounds{10, 10, 11, 11}, 1);
  EXPECT_EQ(tree.query(Bounds{1, 0, 2, 1}), (std::vector<size_t>{3, 9}));  // edge x = 1 touches box 9
  EXPECT_EQ(tree.query(Bounds{0, 0, 6, 6}), (std::vector<size_t>{3, 9}));
  EXPECT_EQ(tree.query(Bounds{20, 20, 30, 30}), std::vector<size_t>{});
  EXPECT_THROW(tree.insert(Bounds{0, 0, 1, 1}, 4), Error);
}

TEST(STRtree, NearestMatchesBruteForce) {
  RandomBoxes r = random_boxes(11);
  STRtree tree;
  EXPECT_FALSE(tree.nearest({0, 0}).has_value());
  STRtree filled;
  for (size_t i = 0; i < r.boxes.size(); ++i) filled.insert(r.boxes[i], i);
  Rng rng(5);
  for (int k = 0; k < 30; ++k) {
    Vec2 p{rng.uniform(-20, 120), rng.uniform(-20, 120)};
    double best = 1e300;
    for (const Bounds& b : r.boxes) best = std::min(best, distance_to_bounds(b, p));
    std::optional<size_t> found = filled.nearest(p);
    ASSERT_TRUE(found.has_value());
    EXPECT_NEAR(distance_to_bounds(r.boxes[*found], p), best, 1e-9);
  }
}

TEST(STRtree, ConcurrentQueriesMatchSerial) {
  RandomBoxes r = random_boxes(3);
  STRtree tree;
  for (size_t i = 0; i < r.boxes.size(); ++i) tree.insert(r.boxes[i], i);
  // Prepared polygons shared by both threads, queried for the first time concurrently.
  std::vector<PreparedGeometry> shapes;
  for (const Bounds& b : r.boxes) {
    Vec2 c{(b.min_x + b.max_x) / 2, (b.min_y + b.max_y) / 2};
    shapes.emplace_back(Geometry::from_box({SE2(c, 0.3), b.max_x - b.min_x + 0.1, b.max_y - b.min_y + 0.1}));
  }
  auto run = [&](std::vector<std::vector<size_t>>& out, Geometry& made) {
    for (const Bounds& w : r.windows) {
      std::vector<size_t> ids;
      Vec2 c{(w.min_x + w.max_x) / 2, (w.min_y + w.max_y) / 2};
      for (size_t id : tree.query(w))
        if (shapes[id].intersects(Geometry::rectangle(w)) || shapes[id].contains_point(c)) ids.push_back(id);
      out.push_back(ids);
    }
    made = Geometry::point({1, 2});  // built on this thread, destroyed on the main one
  };
  std::vector<std::vector<size_t>> first, second, serial;
  Geometry made_first, made_second, made_serial;
  std::thread t1(run, std::ref(first), std::ref(made_first));
  std::thread t2(run, std::ref(second), std::ref(made_second));
  t1.join();
  t2.join();
  run(serial, made_serial);
  EXPECT_EQ(first, serial);
  EXPECT_EQ(second, serial);
  EXPECT_DOUBLE_EQ(made_first.distance(made_second), 0.0);
}

// GEOS's prepared predicates keep per-call scratch state inside the prepared geometry (the
// segment-set intersector's chains): shared prepared shapes queried from two threads at once with
// polygons crossing their boundary crashed generation before PreparedGeometry serialised them.
TEST(PreparedGeometry, ConcurrentIntersectsWithCrossingPolygonsMatchSerial) {
  std::vector<PreparedGeometry> shapes;
  for (int k = 0; k < 4; ++k) {
    Ring ring;
    for (int i = 0; i < 64; ++i) {
      double a = 2 * M_PI * i / 64, r = 10 + 2 * std::sin(5 * a);
      ring.push_back({30.0 * k + r * std::cos(a), r * std::sin(a)});
    }
    shapes.emplace_back(Geometry::polygon(ring));
  }
  auto probe = [](Rng& rng) {
    return Geometry::from_box({SE2(rng.uniform(-15, 105), rng.uniform(-15, 15), rng.uniform(-M_PI, M_PI)), 5, 2});
  };
  auto run = [&](uint64_t seed, int n) {
    Rng rng(seed);
    std::vector<bool> hits;
    for (int i = 0; i < n; ++i) {
      Geometry box = probe(rng);
      for (const auto& shape : shapes) hits.push_back(shape.intersects(box));
    }
    return hits;
  };
  const int n = 20000;
  std::vector<bool> serial_a = run(1, n), serial_b = run(2, n), threaded_a, threaded_b;
  std::thread t([&] { threaded_a = run(1, n); });
  threaded_b = run(2, n);
  t.join();
  EXPECT_EQ(threaded_a, serial_a);
  EXPECT_EQ(threaded_b, serial_b);
  EXPECT_GT(std::count(serial_a.begin(), serial_a.end(), true), 1000);
  EXPECT_GT(std::count(serial_a.begin(), serial_a.end(), false), 1000);
}

}  // namespace
}  // namespace sgdrive
