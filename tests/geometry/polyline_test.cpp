#include "geometry/polyline.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "common/error.h"
#include "common/rng.h"
#include "geometry/geos.h"

namespace sgdrive {
namespace {

// (0,0) -> (4,0) -> (4,3): 4 m east, then 3 m north.
Polyline l_shape() { return Polyline({{0, 0}, {4, 0}, {4, 3}}); }

void expect_points(const Polyline& line, const std::vector<Vec2>& expected) {
  ASSERT_EQ(line.size(), expected.size());
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_NEAR(line.points()[i].x, expected[i].x, 1e-12) << "point " << i;
    EXPECT_NEAR(line.points()[i].y, expected[i].y, 1e-12) << "point " << i;
  }
}

TEST(Polyline, ArcLength) {
  Polyline line = l_shape();
  EXPECT_DOUBLE_EQ(line.length(), 7.0);
  EXPECT_EQ(line.arc_lengths(), (std::vector<double>{0, 4, 7}));
  EXPECT_DOUBLE_EQ(Polyline().length(), 0.0);
  EXPECT_DOUBLE_EQ(Polyline({{1, 1}}).length(), 0.0);
}

TEST(Polyline, PointAndHeadingAt) {
  Polyline line = l_shape();
  Vec2 p = line.point_at(2);
  EXPECT_DOUBLE_EQ(p.x, 2);
  EXPECT_DOUBLE_EQ(p.y, 0);
  p = line.point_at(5);
  EXPECT_DOUBLE_EQ(p.x, 4);
  EXPECT_DOUBLE_EQ(p.y, 1);
  p = line.point_at(-1);  // clamped
  EXPECT_DOUBLE_EQ(p.x, 0);
  p = line.point_at(10);
  EXPECT_DOUBLE_EQ(p.y, 3);
  EXPECT_DOUBLE_EQ(line.heading_at(2), 0.0);
  EXPECT_DOUBLE_EQ(line.heading_at(5), M_PI / 2);
  EXPECT_DOUBLE_EQ(line.heading_at(4), M_PI / 2);  // a joint belongs to the segment it starts
  EXPECT_DOUBLE_EQ(line.heading_at(100), M_PI / 2);
  SE2 pose = line.pose_at(5);
  EXPECT_DOUBLE_EQ(pose.y, 1);
  EXPECT_DOUBLE_EQ(pose.heading, M_PI / 2);
  EXPECT_THROW(Polyline().point_at(0), Error);
}

TEST(Polyline, HeadingSkipsDuplicatedVertices) {
  Polyline line({{0, 0}, {1, 0}, {1, 0}, {1, 1}});
  EXPECT_DOUBLE_EQ(line.heading_at(0.5), 0.0);
  EXPECT_DOUBLE_EQ(line.heading_at(1.5), M_PI / 2);
  Polyline ends_doubled({{0, 0}, {0, 2}, {0, 2}});
  EXPECT_DOUBLE_EQ(ends_doubled.heading_at(2), M_PI / 2);
}

TEST(Polyline, ProjectGivesArcLengthAndSignedOffset) {
  Polyline line = l_shape();
  PolylineProjection left = line.project({2, 1});
  EXPECT_DOUBLE_EQ(left.s, 2);
  EXPECT_DOUBLE_EQ(left.distance, 1);
  EXPECT_DOUBLE_EQ(left.lateral, 1);  // left of travel is positive
  EXPECT_EQ(left.segment, 0u);
  EXPECT_DOUBLE_EQ(left.point.x, 2);

  PolylineProjection right = line.project({2, -1});
  EXPECT_DOUBLE_EQ(right.lateral, -1);

  PolylineProjection north = line.project({5, 2});  // east of the northbound leg: its right
  EXPECT_DOUBLE_EQ(north.s, 6);
  EXPECT_DOUBLE_EQ(north.distance, 1);
  EXPECT_DOUBLE_EQ(north.lateral, -1);
  EXPECT_EQ(north.segment, 1u);

  PolylineProjection corner = line.project({5, -1});  // nearest is the joint (4, 0)
  EXPECT_DOUBLE_EQ(corner.s, 4);
  EXPECT_DOUBLE_EQ(corner.distance, std::sqrt(2.0));

  PolylineProjection beyond = line.project({4, 10});
  EXPECT_DOUBLE_EQ(beyond.s, 7);
  EXPECT_DOUBLE_EQ(beyond.distance, 7);
}

TEST(Polyline, Slice) {
  Polyline line = l_shape();
  Polyline middle = line.slice(2, 5);
  expect_points(middle, {{2, 0}, {4, 0}, {4, 1}});
  EXPECT_DOUBLE_EQ(middle.length(), 3);
  expect_points(line.slice(-5, 100), {{0, 0}, {4, 0}, {4, 3}});
  EXPECT_DOUBLE_EQ(line.slice(5, 2).length(), 0);  // an inverted range is empty
}

TEST(Polyline, OffsetKeepsDistanceAtCorners) {
  Polyline line = l_shape();
  // The left side is the inside of the turn: the corner moves to (3, 1), 1 m from both legs.
  expect_points(line.offset(1), {{0, 1}, {3, 1}, {3, 3}});
  expect_points(line.offset(-1), {{0, -1}, {5, -1}, {5, 3}});
}

TEST(Polyline, Resampled) {
  Polyline line = l_shape();
  expect_points(line.resampled(2), {{0, 0}, {2, 0}, {4, 0}, {4, 2}, {4, 3}});
  expect_points(line.resampled(3.5), {{0, 0}, {3.5, 0}, {4, 3}});
  expect_points(line.resampled(10), {{0, 0}, {4, 3}});
  EXPECT_THROW(line.resampled(0), Error);
}

TEST(Polyline, Reversed) {
  Polyline back = l_shape().reversed();
  expect_points(back, {{4, 3}, {4, 0}, {0, 0}});
  EXPECT_DOUBLE_EQ(back.length(), 7);
  EXPECT_DOUBLE_EQ(back.heading_at(0), -M_PI / 2);
  EXPECT_DOUBLE_EQ(std::abs(back.heading_at(5)), M_PI);
}

// The definition: the first segment (scan order) reaching the minimum distance, written out here
// independently of Polyline's code.
PolylineProjection brute_force_projection(const std::vector<Vec2>& pts, Vec2 p) {
  PolylineProjection best;
  best.distance = std::numeric_limits<double>::infinity();
  std::vector<double> arc{0};
  for (size_t i = 1; i < pts.size(); ++i) arc.push_back(arc.back() + distance(pts[i - 1], pts[i]));
  for (size_t i = 0; i + 1 < pts.size(); ++i) {
    Vec2 a = pts[i], d = pts[i + 1] - a;
    double len2 = dot(d, d);
    double t = len2 > 0 ? std::clamp(dot(p - a, d) / len2, 0.0, 1.0) : 0.0;
    Vec2 q = a + d * t;
    double dist = distance(p, q);
    if (dist < best.distance)
      best = {arc[i] + t * (arc[i + 1] - arc[i]), dist, len2 > 0 ? cross(d, p - a) / std::sqrt(len2) : 0.0, i, q};
  }
  return best;
}

void expect_identical(const PolylineProjection& got, const PolylineProjection& want, const std::string& what) {
  // Bitwise: the tree must not change a single score downstream.
  EXPECT_EQ(got.segment, want.segment) << what;
  EXPECT_EQ(got.distance, want.distance) << what;
  EXPECT_EQ(got.s, want.s) << what;
  EXPECT_EQ(got.lateral, want.lateral) << what;
  EXPECT_EQ(got.point.x, want.point.x) << what;
  EXPECT_EQ(got.point.y, want.point.y) << what;
}

// Random walks (smooth roads, hairpins, zero-length segments) at NAVSIM-like UTM offsets, queried
// near and far; a grid walk and a doubled-back line give exact distance ties between segments.
TEST(Polyline, TreeProjectionEqualsBruteForce) {
  Rng rng(7);
  int queries = 0;
  for (int line_index = 0; line_index < 60; ++line_index) {
    const bool on_grid = line_index % 3 == 0;
    const size_t n = size_t(rng.integer(2, 400));
    const Vec2 origin = line_index % 2 ? Vec2{664000.0, 3997000.0} : Vec2{0, 0};
    std::vector<Vec2> pts{origin};
    double heading = rng.uniform(-M_PI, M_PI);
    while (pts.size() < n) {
      if (on_grid) {  // unit steps on integer coordinates
        const int dir = int(rng.integer(0, 3));
        pts.push_back(pts.back() + Vec2{double(dir == 0) - double(dir == 1), double(dir == 2) - double(dir == 3)});
      } else if (rng.bernoulli(0.05)) {
        pts.push_back(pts.back());  // duplicated vertex
      } else {
        heading += rng.bernoulli(0.05) ? rng.uniform(-3, 3) : rng.normal(0, 0.1);
        pts.push_back(pts.back() + Vec2{std::cos(heading), std::sin(heading)} * rng.uniform(0.1, 3));
      }
    }
    if (line_index == 1) {  // there and back again: every segment has an exactly overlapping twin
      pts = {origin};
      for (int i = 1; i <= 40; ++i) pts.push_back(origin + Vec2{double(i), 0});
      for (int i = 39; i >= 0; --i) pts.push_back(origin + Vec2{double(i), 0});
    }
    const Polyline line(pts);
    for (int q = 0; q < 200; ++q) {
      const Vec2& anchor = pts[size_t(rng.integer(0, int64_t(pts.size()) - 1))];
      const double spread = q % 4 == 0 ? 200.0 : 3.0;
      Vec2 p = anchor + Vec2{rng.uniform(-spread, spread), rng.uniform(-spread, spread)};
      if (on_grid && q % 2 == 0) p = {std::round(p.x * 2) / 2, std::round(p.y * 2) / 2};  // half-grid: ties
      const std::string what = "line " + std::to_string(line_index) + " query " + std::to_string(q);
      expect_identical(line.project(p), brute_force_projection(pts, p), what);
      expect_identical(line.project_by_scan(p), brute_force_projection(pts, p), what);
      ++queries;
    }
  }
  EXPECT_EQ(queries, 60 * 200);
}

TEST(Polyline, TreeProjectionOfNonFiniteQueryMatchesScan) {
  std::vector<Vec2> pts;
  for (int i = 0; i < 50; ++i) pts.push_back({double(i), 0.5 * i});
  const Polyline line(pts);
  const Vec2 nan_point{std::nan(""), 1.0};
  const PolylineProjection got = line.project(nan_point);
  EXPECT_TRUE(std::isinf(got.distance));  // no segment is closer than infinity to NaN
  EXPECT_EQ(got.segment, 0u);
  expect_identical(got, brute_force_projection(pts, nan_point), "NaN query");
}

TEST(Polyline, WithinByHand) {
  const Polyline line = l_shape();  // (0,0) -> (4,0) -> (4,3)
  EXPECT_TRUE(line.within({2, 0.5}, 0.5));     // 0.5 m above the first leg: the limit counts
  EXPECT_FALSE(line.within({2, 0.51}, 0.5));
  EXPECT_TRUE(line.within({4.3, 1.5}, 0.5));   // 0.3 m right of the second leg
  EXPECT_FALSE(line.within({5, 4}, 1.4));      // √2 from the end point (4, 3)
  EXPECT_TRUE(line.within({5, 4}, 1.415));
  EXPECT_TRUE(Polyline({{1, 1}}).within({1, 2}, 1));
  EXPECT_FALSE(Polyline({{1, 1}}).within({1, 2.5}, 1));
}

// Shapely's point.distance(line) is GEOS's: within(p, d) must hold at GEOS's own distance d and
// fail just below it, on long (tree) and short (scan) lines at UTM-like offsets.
TEST(Polyline, WithinDecidesAtGeosDistance) {
  Rng rng(11);
  for (int line_index = 0; line_index < 20; ++line_index) {
    const Vec2 origin = line_index % 2 ? Vec2{664000.0, 3997000.0} : Vec2{0, 0};
    std::vector<Vec2> pts{origin};
    double heading = rng.uniform(-M_PI, M_PI);
    const size_t n = line_index % 4 == 0 ? 6 : 300;
    while (pts.size() < n) {
      heading += rng.normal(0, 0.2);
      pts.push_back(pts.back() + Vec2{std::cos(heading), std::sin(heading)} * rng.uniform(0.1, 3));
    }
    const Polyline line(pts);
    const Geometry linestring = Geometry::linestring(pts);
    for (int q = 0; q < 100; ++q) {
      const Vec2& anchor = pts[size_t(rng.integer(0, int64_t(pts.size()) - 1))];
      const Vec2 p = anchor + Vec2{rng.uniform(-2, 2), rng.uniform(-2, 2)};
      const double d = linestring.distance(Geometry::point(p));
      EXPECT_TRUE(line.within(p, d)) << line_index << " " << q;
      EXPECT_FALSE(line.within(p, std::nextafter(d, 0.0))) << line_index << " " << q;
    }
  }
}

}  // namespace
}  // namespace sgdrive
