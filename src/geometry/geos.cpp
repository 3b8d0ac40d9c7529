#define GEOS_USE_ONLY_R_API
#include "geometry/geos.h"

#include <geos_c.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <mutex>

#include "common/error.h"

namespace sgdrive {
namespace {

// ---- contexts ------------------------------------------------------------------------------

struct Context {
  GEOSContextHandle_t handle = nullptr;
  std::string error;
};

void capture_error(const char* message, void* context) { static_cast<Context*>(context)->error = message; }
void ignore_notice(const char*, void*) {}

// Contexts are never finished. Each owns a GEOS GeometryFactory that counts the geometries built
// with it in a plain (non-atomic) int, and geometries cross threads here (built on one, used or
// destroyed on another), so that count can be raced; finishing a context deletes its factory once
// the count reads zero, which a raced count could make premature. Instead a thread that ends
// hands its context to the next new thread, so there are never more than the peak thread count.
struct ContextPool {
  std::mutex mutex;
  std::vector<Context*> free;
};
ContextPool& context_pool() {
  static ContextPool* pool = new ContextPool;  // never destroyed: threads may outlive statics
  return *pool;
}

Context* acquire_context() {
  ContextPool& pool = context_pool();
  {
    std::lock_guard<std::mutex> lock(pool.mutex);
    if (!pool.free.empty()) {
      Context* context = pool.free.back();
      pool.free.pop_back();
      return context;
    }
  }
  auto* context = new Context;
  context->handle = GEOS_init_r();
  if (!context->handle) fail("GEOS: could not create a context");
  GEOSContext_setErrorMessageHandler_r(context->handle, capture_error, context);
  GEOSContext_setNoticeMessageHandler_r(context->handle, ignore_notice, nullptr);
  return context;
}

// A plain pointer (no destructor) stays usable while the thread's other thread_local and static
// objects are destroyed; the returner hands the context back when the thread ends. A geometry
// destroyed even later takes a fresh context, which is then simply not returned.
thread_local Context* thread_context = nullptr;
struct ContextReturner {
  ~ContextReturner() {
    ContextPool& pool = context_pool();
    std::lock_guard<std::mutex> lock(pool.mutex);
    pool.free.push_back(thread_context);
    thread_context = nullptr;
  }
};

Context& context() {
  if (!thread_context) {
    thread_context = acquire_context();
    thread_local ContextReturner returner;  // constructed on the first pass only
  }
  return *thread_context;
}
GEOSContextHandle_t ctx() { return context().handle; }

[[noreturn]] void geos_failed(const char* operation) {
  std::string message = std::move(context().error);
  context().error.clear();
  fail("GEOS {} failed: {}", operation, message.empty() ? "unknown error" : message);
}

template <typename T>
T* check(T* result, const char* operation) {
  if (!result) geos_failed(operation);
  return result;
}

// GEOS predicates return 0 / 1, or 2 on an exception.
bool check_predicate(char result, const char* operation) {
  if (result == 2) geos_failed(operation);
  return result == 1;
}

const GEOSGeometry* non_null(const Geometry& g) {
  require(bool(g), "GEOS: operation on a null geometry");
  return g.get();
}

// ---- construction --------------------------------------------------------------------------

void require_finite(Vec2 p, const char* what, size_t index) {
  require(std::isfinite(p.x) && std::isfinite(p.y), "{}: vertex {} is not finite ({}, {})", what,
          index, p.x, p.y);
}

GEOSCoordSequence* coord_sequence(const std::vector<Vec2>& points, bool close, const char* what) {
  bool add_closing = close && !points.empty() && !(points.front() == points.back());
  size_t n = points.size() + (add_closing ? 1 : 0);
  GEOSCoordSequence* seq = check(GEOSCoordSeq_create_r(ctx(), unsigned(n), 2), what);
  for (size_t i = 0; i < n; ++i) {
    Vec2 p = i < points.size() ? points[i] : points.front();
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) {
      GEOSCoordSeq_destroy_r(ctx(), seq);
      require_finite(p, what, i);
    }
    GEOSCoordSeq_setXY_r(ctx(), seq, unsigned(i), p.x, p.y);
  }
  return seq;
}

GEOSGeometry* linear_ring(const Ring& ring, const char* what) {
  size_t distinct = ring.size() - (ring.size() > 1 && ring.front() == ring.back() ? 1 : 0);
  require(distinct >= 3, "{}: a ring needs at least 3 vertices, got {}", what, distinct);
  return check(GEOSGeom_createLinearRing_r(ctx(), coord_sequence(ring, true, what)), what);
}

Ring ring_points(const GEOSGeometry* ring) {
  const GEOSCoordSequence* seq = check(GEOSGeom_getCoordSeq_r(ctx(), ring), "ring coordinates");
  unsigned n = 0;
  GEOSCoordSeq_getSize_r(ctx(), seq, &n);
  Ring points;
  for (unsigned i = 0; i + 1 < n; ++i) {  // the last vertex repeats the first
    double x = 0, y = 0;
    GEOSCoordSeq_getXY_r(ctx(), seq, i, &x, &y);
    points.push_back({x, y});
  }
  return points;
}

void collect_rings(const GEOSGeometry* g, std::vector<PolygonRings>& out) {
  int type = GEOSGeomTypeId_r(ctx(), g);
  if (type == GEOS_POLYGON) {
    if (GEOSisEmpty_r(ctx(), g) == 1) return;
    PolygonRings polygon;
    polygon.exterior = ring_points(check(GEOSGetExteriorRing_r(ctx(), g), "exterior ring"));
    int holes = GEOSGetNumInteriorRings_r(ctx(), g);
    for (int i = 0; i < holes; ++i)
      polygon.holes.push_back(ring_points(check(GEOSGetInteriorRingN_r(ctx(), g, i), "interior ring")));
    out.push_back(std::move(polygon));
  } else if (type == GEOS_MULTIPOLYGON || type == GEOS_GEOMETRYCOLLECTION) {
    int parts = GEOSGetNumGeometries_r(ctx(), g);
    for (int i = 0; i < parts; ++i) collect_rings(GEOSGetGeometryN_r(ctx(), g, i), out);
  }
}

// Takes the parts' ownership into a GEOS collection.
GEOSGeometry* make_collection(std::vector<Geometry>& parts, const char* what) {
  std::vector<GEOSGeometry*> raw;
  raw.reserve(parts.size());
  for (const Geometry& part : parts) require(bool(part), "{}: a part is a null geometry", what);
  for (Geometry& part : parts) raw.push_back(part.release());
  return check(GEOSGeom_createCollection_r(ctx(), GEOS_GEOMETRYCOLLECTION, raw.data(), unsigned(raw.size())),
               what);
}

}  // namespace

// ---- Geometry ------------------------------------------------------------------------------

Geometry::Geometry(GEOSGeom_t* owned) : geom_(owned) {}

Geometry::~Geometry() {
  if (geom_) GEOSGeom_destroy_r(ctx(), geom_);
}

Geometry& Geometry::operator=(Geometry&& other) noexcept {
  if (this != &other) {
    if (geom_) GEOSGeom_destroy_r(ctx(), geom_);
    geom_ = other.geom_;
    other.geom_ = nullptr;
  }
  return *this;
}

GEOSGeom_t* Geometry::release() {
  GEOSGeom_t* g = geom_;
  geom_ = nullptr;
  return g;
}

Geometry Geometry::clone() const { return Geometry(check(GEOSGeom_clone_r(ctx(), non_null(*this)), "clone")); }

Geometry Geometry::polygon(const Ring& shell, const std::vector<Ring>& holes) {
  // Built ring by ring so that a bad ring never leaks the ones already made.
  Geometry shell_ring(linear_ring(shell, "polygon shell"));
  std::vector<Geometry> hole_rings;
  for (const Ring& hole : holes) hole_rings.emplace_back(linear_ring(hole, "polygon hole"));
  std::vector<GEOSGeometry*> raw_holes;
  for (Geometry& hole : hole_rings) raw_holes.push_back(hole.release());
  return Geometry(check(GEOSGeom_createPolygon_r(ctx(), shell_ring.release(), raw_holes.data(),
                                                 unsigned(raw_holes.size())),
                        "polygon"));
}

Geometry Geometry::from_box(const OrientedBox& box) { return quad(box.corners()); }

Geometry Geometry::quad(const Quad& ring) { return polygon(Ring(ring.begin(), ring.end())); }

Geometry Geometry::rectangle(const Bounds& b) {
  require(b.valid(), "rectangle: invalid bounds [{}, {}] x [{}, {}]", b.min_x, b.max_x, b.min_y, b.max_y);
  require_finite({b.min_x, b.min_y}, "rectangle", 0);
  require_finite({b.max_x, b.max_y}, "rectangle", 1);
  return Geometry(check(GEOSGeom_createRectangle_r(ctx(), b.min_x, b.min_y, b.max_x, b.max_y), "rectangle"));
}

Geometry Geometry::linestring(const std::vector<Vec2>& points) {
  require(points.size() >= 2, "linestring: needs at least 2 points, got {}", points.size());
  return Geometry(check(GEOSGeom_createLineString_r(ctx(), coord_sequence(points, false, "linestring")),
                        "linestring"));
}

Geometry Geometry::point(Vec2 p) {
  require_finite(p, "point", 0);
  return Geometry(check(GEOSGeom_createPointFromXY_r(ctx(), p.x, p.y), "point"));
}

Geometry Geometry::collection(std::vector<Geometry> parts) {
  return Geometry(make_collection(parts, "collection"));
}

Geometry Geometry::union_all(std::vector<Geometry> parts) {
  Geometry all(make_collection(parts, "union_all"));
  return Geometry(check(GEOSUnaryUnion_r(ctx(), all.get()), "union_all"));
}

bool Geometry::intersects(const Geometry& o) const {
  return check_predicate(GEOSIntersects_r(ctx(), non_null(*this), non_null(o)), "intersects");
}
bool Geometry::contains(const Geometry& o) const {
  return check_predicate(GEOSContains_r(ctx(), non_null(*this), non_null(o)), "contains");
}
bool Geometry::within(const Geometry& o) const {
  return check_predicate(GEOSWithin_r(ctx(), non_null(*this), non_null(o)), "within");
}
bool Geometry::covers(const Geometry& o) const {
  return check_predicate(GEOSCovers_r(ctx(), non_null(*this), non_null(o)), "covers");
}
bool Geometry::touches(const Geometry& o) const {
  return check_predicate(GEOSTouches_r(ctx(), non_null(*this), non_null(o)), "touches");
}
// DE-9IM contains needs the point in the interior, so the boundary is excluded (Shapely's rule).
bool Geometry::contains_point(Vec2 p) const { return contains(point(p)); }

double Geometry::distance(const Geometry& o) const {
  double d = 0;
  if (!GEOSDistance_r(ctx(), non_null(*this), non_null(o), &d)) geos_failed("distance");
  return d;
}
double Geometry::area() const {
  double a = 0;
  if (!GEOSArea_r(ctx(), non_null(*this), &a)) geos_failed("area");
  return a;
}
double Geometry::length() const {
  double l = 0;
  if (!GEOSLength_r(ctx(), non_null(*this), &l)) geos_failed("length");
  return l;
}

Geometry Geometry::buffer(double distance, CapStyle cap, int quad_segments, JoinStyle join) const {
  require(std::isfinite(distance), "buffer: distance is not finite");
  require(quad_segments >= 1, "buffer: quad_segments must be >= 1, got {}", quad_segments);
  const double mitre_limit = 5.0;  // Shapely's default
  return Geometry(check(GEOSBufferWithStyle_r(ctx(), non_null(*this), distance, quad_segments, int(cap), int(join),
                                              mitre_limit),
                        "buffer"));
}

Geometry Geometry::intersection(const Geometry& o) const {
  return Geometry(check(GEOSIntersection_r(ctx(), non_null(*this), non_null(o)), "intersection"));
}
Geometry Geometry::union_with(const Geometry& o) const {
  return Geometry(check(GEOSUnion_r(ctx(), non_null(*this), non_null(o)), "union"));
}
Geometry Geometry::difference(const Geometry& o) const {
  return Geometry(check(GEOSDifference_r(ctx(), non_null(*this), non_null(o)), "difference"));
}

Vec2 Geometry::centroid() const {
  require(!is_empty(), "centroid of an empty geometry");
  Geometry c(check(GEOSGetCentroid_r(ctx(), non_null(*this)), "centroid"));
  Vec2 p;
  if (!GEOSGeomGetX_r(ctx(), c.get(), &p.x) || !GEOSGeomGetY_r(ctx(), c.get(), &p.y)) geos_failed("centroid");
  return p;
}

Bounds Geometry::bounds() const {
  Bounds b;
  if (is_empty()) return b;
  if (!GEOSGeom_getXMin_r(ctx(), geom_, &b.min_x) || !GEOSGeom_getYMin_r(ctx(), geom_, &b.min_y) ||
      !GEOSGeom_getXMax_r(ctx(), geom_, &b.max_x) || !GEOSGeom_getYMax_r(ctx(), geom_, &b.max_y))
    geos_failed("bounds");
  return b;
}

bool Geometry::is_empty() const { return check_predicate(GEOSisEmpty_r(ctx(), non_null(*this)), "is_empty"); }
bool Geometry::is_valid() const { return check_predicate(GEOSisValid_r(ctx(), non_null(*this)), "is_valid"); }

std::string Geometry::invalid_reason() const {
  char* reason = check(GEOSisValidReason_r(ctx(), non_null(*this)), "is_valid_reason");
  std::string text = reason;
  GEOSFree_r(ctx(), reason);
  return text;
}

Geometry Geometry::make_valid() const {
  return Geometry(check(GEOSMakeValid_r(ctx(), non_null(*this)), "make_valid"));
}

std::string Geometry::type() const {
  char* name = check(GEOSGeomType_r(ctx(), non_null(*this)), "type");
  std::string text = name;
  GEOSFree_r(ctx(), name);
  return text;
}

std::vector<PolygonRings> Geometry::rings() const {
  std::vector<PolygonRings> out;
  collect_rings(non_null(*this), out);
  return out;
}

// ---- PreparedGeometry ----------------------------------------------------------------------

PreparedGeometry::PreparedGeometry(Geometry geometry) : geometry_(std::move(geometry)) {
  prepared_ = check(GEOSPrepare_r(ctx(), non_null(geometry_)), "prepare");
}

void PreparedGeometry::destroy() {
  if (prepared_) GEOSPreparedGeom_destroy_r(ctx(), prepared_);
  prepared_ = nullptr;
}

PreparedGeometry::~PreparedGeometry() { destroy(); }

PreparedGeometry::PreparedGeometry(PreparedGeometry&& other) noexcept
    : geometry_(std::move(other.geometry_)), prepared_(other.prepared_), mutex_(std::move(other.mutex_)) {
  other.prepared_ = nullptr;
}

PreparedGeometry& PreparedGeometry::operator=(PreparedGeometry&& other) noexcept {
  if (this != &other) {
    destroy();  // before the geometry it refers to
    geometry_ = std::move(other.geometry_);
    prepared_ = other.prepared_;
    mutex_ = std::move(other.mutex_);
    other.prepared_ = nullptr;
  }
  return *this;
}

template <typename Predicate>
bool PreparedGeometry::locked(const char* what, Predicate predicate) const {
  require(prepared_ != nullptr, "GEOS: use of a moved-from prepared geometry");
  std::lock_guard<std::mutex> lock(*mutex_);
  return check_predicate(predicate(), what);
}

bool PreparedGeometry::intersects(const Geometry& o) const {
  return locked("prepared intersects", [&] { return GEOSPreparedIntersects_r(ctx(), prepared_, non_null(o)); });
}
bool PreparedGeometry::contains(const Geometry& o) const {
  return locked("prepared contains", [&] { return GEOSPreparedContains_r(ctx(), prepared_, non_null(o)); });
}
bool PreparedGeometry::covers(const Geometry& o) const {
  return locked("prepared covers", [&] { return GEOSPreparedCovers_r(ctx(), prepared_, non_null(o)); });
}
bool PreparedGeometry::contains_point(Vec2 p) const { return contains(Geometry::point(p)); }

// ---- STRtree -------------------------------------------------------------------------------

namespace {
// What a tree item points at: its id and the shape nearest() measures distance to. A deque keeps
// the addresses stable while items are added.
struct TreeItem {
  size_t id;
  Geometry shape;
};
}  // namespace

struct STRtree::State {
  GEOSSTRtree* tree = nullptr;
  std::deque<TreeItem> items;
  std::once_flag build_once;
  bool built = false;
  ~State() {
    if (tree) GEOSSTRtree_destroy_r(ctx(), tree);
  }
};

STRtree::STRtree(size_t node_capacity) : state_(std::make_unique<State>()) {
  require(node_capacity >= 2, "STRtree: node capacity must be >= 2, got {}", node_capacity);
  state_->tree = check(GEOSSTRtree_create_r(ctx(), node_capacity), "STRtree create");
}

STRtree::~STRtree() = default;
STRtree::STRtree(STRtree&&) noexcept = default;
STRtree& STRtree::operator=(STRtree&&) noexcept = default;

void STRtree::insert(const Bounds& bounds, size_t id) { add(Geometry::rectangle(bounds), id); }
void STRtree::insert(const Geometry& geometry, size_t id) { add(geometry.clone(), id); }

void STRtree::add(Geometry shape, size_t id) {
  require(!state_->built, "STRtree: insert after the first query");
  if (shape.is_empty()) return;  // no envelope: GEOS would not index it either
  state_->items.push_back({id, std::move(shape)});
  TreeItem& item = state_->items.back();
  GEOSSTRtree_insert_r(ctx(), state_->tree, item.shape.get(), &item);
}

size_t STRtree::size() const { return state_->items.size(); }

// Any GEOS query builds GEOS's tree; this one, under call_once, makes sure that happens exactly
// once and before every other query. (Nothing in it throws: an exception leaving call_once hangs
// later callers on some platforms, GCC bug 66146.)
void STRtree::build(const Geometry& probe) const {
  std::call_once(state_->build_once, [&] {
    GEOSSTRtree_query_r(ctx(), state_->tree, probe.get(), [](void*, void*) {}, nullptr);
    state_->built = true;
  });
}

std::vector<size_t> STRtree::query(const Bounds& bounds) const {
  std::vector<size_t> ids;
  if (!bounds.valid()) return ids;
  Geometry window = Geometry::rectangle(bounds);
  build(window);
  auto collect = [](void* item, void* out) {
    static_cast<std::vector<size_t>*>(out)->push_back(static_cast<const TreeItem*>(item)->id);
  };
  GEOSSTRtree_query_r(ctx(), state_->tree, window.get(), collect, &ids);
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  return ids;
}

std::optional<size_t> STRtree::nearest(Vec2 p) const {
  TreeItem query{0, Geometry::point(p)};
  build(query.shape);
  if (state_->items.empty()) return std::nullopt;
  // geos_c.h documents zero as success, but GEOS 3.11 treats zero as failure ("Failed to compute
  // distance"); GEOSDistance_r's own 1-on-success is what it expects.
  auto distance = [](const void* a, const void* b, double* d, void*) -> int {
    return GEOSDistance_r(ctx(), static_cast<const TreeItem*>(a)->shape.get(),
                          static_cast<const TreeItem*>(b)->shape.get(), d);
  };
  const void* found =
      GEOSSTRtree_nearest_generic_r(ctx(), state_->tree, &query, query.shape.get(), distance, nullptr);
  if (!found) geos_failed("STRtree nearest");
  return static_cast<const TreeItem*>(found)->id;
}

}  // namespace sgdrive
