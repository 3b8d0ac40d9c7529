// GEOS, the engine under Shapely, for the predicates NAVSIM's scorer relies on (docs/reference/navsim.md §4):
// same edge cases as Shapely, e.g. a point on a polygon's boundary is not contained, and touching
// polygons intersect. An RAII layer over the reentrant C API (geos_c.h, GEOS 3.11, *_r only).
//
// Threads: every thread gets its own GEOS context, created on first use; GEOS errors become
// sgdrive::Error carrying GEOS's message. A Geometry, a PreparedGeometry and a built STRtree may
// be read from many threads at once (the last two build their lazy GEOS indexes up front, see
// below); writing (moving, assigning, STRtree::insert) needs exclusive access as usual.
#pragma once

#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "geometry/box.h"
#include "geometry/polygon.h"

// GEOS's opaque types (geos_c.h declares them the same way); kept out of this header so that
// users need not include geos_c.h.
struct GEOSGeom_t;
struct GEOSPrepGeom_t;
struct GEOSSTRtree_t;

namespace sgdrive {

// Shapely's cap_style / join_style (the numbers are GEOS's).
enum class CapStyle { round = 1, flat = 2, square = 3 };
enum class JoinStyle { round = 1, mitre = 2, bevel = 3 };

// One polygon's rings, without the repeated closing vertex.
struct PolygonRings {
  Ring exterior;
  std::vector<Ring> holes;
};

class Geometry {
 public:
  Geometry() = default;  // null: holds no geometry; every operation on it throws Error
  explicit Geometry(GEOSGeom_t* owned);  // takes ownership
  ~Geometry();
  Geometry(Geometry&& other) noexcept : geom_(other.geom_) { other.geom_ = nullptr; }
  Geometry& operator=(Geometry&& other) noexcept;
  Geometry(const Geometry&) = delete;
  Geometry& operator=(const Geometry&) = delete;
  Geometry clone() const;

  // Rings are given without the closing vertex (it is added); coordinates must be finite.
  static Geometry polygon(const Ring& shell, const std::vector<Ring>& holes = {});
  // Ring FL -> RL -> RR -> FR -> FL (docs/reference/navsim.md §3.3), as NAVSIM builds agent and ego polygons.
  static Geometry from_box(const OrientedBox& box);
  static Geometry quad(const Quad& ring);  // the polygon of a four-vertex ring, e.g. box corners
  static Geometry rectangle(const Bounds& bounds);  // axis-aligned polygon
  static Geometry linestring(const std::vector<Vec2>& points);
  static Geometry point(Vec2 p);
  static Geometry collection(std::vector<Geometry> parts);  // GeometryCollection, parts moved in
  static Geometry union_all(std::vector<Geometry> parts);   // Shapely's unary_union

  // Shapely's binary predicates (DE-9IM): intersects counts touching; contains / within are
  // strict on the boundary, covers is not.
  bool intersects(const Geometry& other) const;
  bool contains(const Geometry& other) const;
  bool within(const Geometry& other) const;
  bool covers(const Geometry& other) const;
  bool touches(const Geometry& other) const;
  // Strict interior: a point on the boundary is outside (docs/reference/navsim.md §4; polygon.contains(Point)).
  bool contains_point(Vec2 p) const;

  double distance(const Geometry& other) const;
  double area() const;
  double length() const;  // perimeter for polygons
  Geometry buffer(double distance, CapStyle cap = CapStyle::round, int quad_segments = 8,
                  JoinStyle join = JoinStyle::round) const;
  Geometry intersection(const Geometry& other) const;
  Geometry union_with(const Geometry& other) const;
  Geometry difference(const Geometry& other) const;
  Vec2 centroid() const;  // throws Error for an empty geometry
  Bounds bounds() const;  // invalid (default) Bounds for an empty geometry

  bool is_empty() const;
  bool is_valid() const;
  std::string invalid_reason() const;  // GEOS's explanation, "Valid Geometry" when valid
  Geometry make_valid() const;
  std::string type() const;  // "Polygon", "MultiPolygon", "GeometryCollection", ...
  // The rings of every polygon in this geometry (non-polygonal parts are skipped), for drawing.
  std::vector<PolygonRings> rings() const;

  explicit operator bool() const { return geom_ != nullptr; }
  const GEOSGeom_t* get() const { return geom_; }
  GEOSGeom_t* release();  // gives up ownership

 private:
  GEOSGeom_t* geom_ = nullptr;
};

// A geometry with GEOS's indexes for fast repeated predicates against it (GEOSPrepare). GEOS
// builds those indexes lazily, and its prepared predicates also keep per-call scratch state inside
// the prepared geometry (the segment-set intersector's monotone chains), so two concurrent
// predicates on one prepared geometry corrupt each other. Each predicate therefore holds this
// object's mutex: a shared const PreparedGeometry is thread-safe, and queries of different
// objects still run in parallel.
class PreparedGeometry {
 public:
  explicit PreparedGeometry(Geometry geometry);
  ~PreparedGeometry();
  PreparedGeometry(PreparedGeometry&& other) noexcept;
  PreparedGeometry& operator=(PreparedGeometry&& other) noexcept;
  PreparedGeometry(const PreparedGeometry&) = delete;
  PreparedGeometry& operator=(const PreparedGeometry&) = delete;

  const Geometry& geometry() const { return geometry_; }
  bool intersects(const Geometry& other) const;
  bool contains(const Geometry& other) const;
  bool covers(const Geometry& other) const;
  bool contains_point(Vec2 p) const;  // strict interior, as Geometry::contains_point

 private:
  template <typename Predicate>
  bool locked(const char* what, Predicate predicate) const;
  void destroy();

  Geometry geometry_;
  const GEOSPrepGeom_t* prepared_ = nullptr;
  std::unique_ptr<std::mutex> mutex_ = std::make_unique<std::mutex>();
};

// GEOS's packed R-tree over item envelopes. Insert everything, then query. The tree is built once,
// under std::call_once, by the first query (GEOS would otherwise build it inside whichever query
// comes first, mutating it); after that queries only read and may run on many threads at once.
// Inserting after the first query throws Error.
class STRtree {
 public:
  explicit STRtree(size_t node_capacity = 10);
  ~STRtree();
  STRtree(STRtree&&) noexcept;
  STRtree& operator=(STRtree&&) noexcept;

  void insert(const Bounds& bounds, size_t id);
  void insert(const Geometry& geometry, size_t id);  // indexed by its envelope; a copy is kept
  size_t size() const;

  // Ids of the items whose envelope intersects `bounds` (touching counts), ascending, unique.
  std::vector<size_t> query(const Bounds& bounds) const;
  // Id of the item whose geometry (or inserted bounds rectangle) is nearest to p; nullopt when
  // the tree is empty. Among items at equal distance GEOS picks one (deterministically).
  std::optional<size_t> nearest(Vec2 p) const;

 private:
  struct State;
  void add(Geometry shape, size_t id);
  void build(const Geometry& probe) const;
  std::unique_ptr<State> state_;
};

}  // namespace sgdrive
