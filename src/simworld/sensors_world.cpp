// The static 3-D town the sensors see (docs/reference/simworld.md §5), built from the map's layers: flat surfaces
// (roads, car parks, markings) a centimetre or so apart so the z-buffer orders them, raised kerbs and
// walkways with their side walls, traffic signals at the far side of signalised approaches, street
// lamps, and buildings / trees on the free land between the roads.
#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "common/error.h"
#include "simworld/sensors.h"

namespace sgdrive {
namespace {

using Vec3 = SensorWorld::Vec3;
using Tri2 = std::array<Vec2, 3>;

// Surface heights for the camera. The differences are what the z-buffer needs: at 80 m from a
// camera 1.5 m high, 1 cm of height is 0.5 m of depth (far above float precision).
constexpr double kCarparkZ = 0.01, kRoadZ = 0.02, kMarkingZ = 0.035;
constexpr double kMarkingWidth = 0.12;      // US lane lines: 4–6 in
constexpr double kDashLength = 3.0, kDashPeriod = 12.0;  // 10 ft dashes, 30 ft gaps
constexpr double kKerbWidth = 0.25;
constexpr double kMargin = 100;             // grass around the map so the horizon is not bare
constexpr double kWallPiece = 2.5;          // walls split so each piece sits in one cell

// Where the LiDAR looks first when several flat surfaces overlap: raised > markings > road > car park.
int surface_rank(Material m) {
  switch (m) {
    case Material::kerb: case Material::walkway: return 0;
    case Material::marking_white: case Material::marking_yellow: return 1;
    case Material::road: return 2;
    default: return 3;
  }
}

double distance_to_segment(Vec2 p, Vec2 a, Vec2 b) {
  Vec2 d = b - a;
  double len2 = dot(d, d);
  double t = len2 > 0 ? std::clamp(dot(p - a, d) / len2, 0.0, 1.0) : 0.0;
  return distance(p, a + d * t);
}

// Drops the vertices within kSimplifyTolerance of the straight line that replaces them (maps
// sample roads every metre; a straight road needs 2 vertices per side, not 200). Open line: the
// end points stay.
constexpr double kSimplifyTolerance = 0.02;
std::vector<Vec2> simplify(const std::vector<Vec2>& points) {
  std::vector<Vec2> kept;
  for (Vec2 p : points)
    if (kept.empty() || distance(p, kept.back()) > 1e-6) kept.push_back(p);
  if (kept.size() < 3) return kept;
  std::vector<Vec2> in = std::move(kept);
  kept = {in.front()};
  size_t anchor = 0;
  for (size_t end = 2; end < in.size(); ++end) {
    bool fits = true;
    for (size_t k = anchor + 1; k < end && fits; ++k)
      fits = distance_to_segment(in[k], in[anchor], in[end]) <= kSimplifyTolerance;
    if (!fits) kept.push_back(in[end - 1]), anchor = end - 1;
  }
  kept.push_back(in.back());
  return kept;
}

Polyline simplify(const Polyline& line) { return Polyline(simplify(line.points())); }

// A ring simplified as above, counter-clockwise, without a repeated closing vertex.
Ring clean_ring(const Ring& in) {
  if (in.size() < 3) return {};
  // Start at the vertex farthest from vertex 0: surely a corner worth keeping.
  size_t far = 0;
  for (size_t i = 1; i < in.size(); ++i)
    if (distance(in[i], in[0]) > distance(in[far], in[0])) far = i;
  Ring ring(in.begin() + far, in.end());
  ring.insert(ring.end(), in.begin(), in.begin() + far + 1);  // closed: ends where it starts
  ring = simplify(ring);
  ring.pop_back();
  if (ring.size() >= 3 && signed_area(ring) < 0) std::reverse(ring.begin(), ring.end());
  return ring.size() >= 3 ? ring : Ring{};
}

bool inside_triangle(Vec2 p, Vec2 a, Vec2 b, Vec2 c) {
  return cross(b - a, p - a) >= 0 && cross(c - b, p - b) >= 0 && cross(a - c, p - c) >= 0;
}

// Ear clipping of a simple polygon, always cutting the ear with the shortest diagonal: a road
// polygon becomes a strip of road-wide triangles instead of a fan of long slivers. A ring that is
// not simple (it happens in imported maps) finishes as a fan of what remains rather than failing.
std::vector<Tri2> triangulate(const Ring& input) {
  Ring ring = clean_ring(input);
  const size_t n = ring.size();
  std::vector<Tri2> out;
  if (n < 3) return out;
  std::vector<size_t> prev(n), next(n);
  for (size_t i = 0; i < n; ++i) prev[i] = (i + n - 1) % n, next[i] = (i + 1) % n;
  // Diagonal length of the ear at i, or infinity when i is not an ear.
  auto ear = [&](size_t i) {
    Vec2 a = ring[prev[i]], b = ring[i], c = ring[next[i]];
    if (cross(b - a, c - b) <= 0) return HUGE_VAL;  // reflex corner
    for (size_t j = next[next[i]]; j != prev[i]; j = next[j])
      if (inside_triangle(ring[j], a, b, c)) return HUGE_VAL;
    return distance(a, c);
  };
  std::vector<double> score(n);
  for (size_t i = 0; i < n; ++i) score[i] = ear(i);
  size_t first = 0;
  for (size_t left = n; left > 3; --left) {
    size_t best = first;
    for (size_t i = next[first]; i != first; i = next[i])
      if (score[i] < score[best]) best = i;
    if (score[best] == HUGE_VAL) break;
    out.push_back({ring[prev[best]], ring[best], ring[next[best]]});
    size_t a = prev[best], c = next[best];
    next[a] = c, prev[c] = a, first = a;
    score[a] = ear(a), score[c] = ear(c);
  }
  for (size_t i = next[first]; next[i] != first; i = next[i]) out.push_back({ring[first], ring[i], ring[next[i]]});
  return out;
}

// Sutherland–Hodgman against one half-plane: keeps the points with dot(n, p) <= c.
std::vector<Vec2> clip(const std::vector<Vec2>& poly, Vec2 n, double c) {
  std::vector<Vec2> out;
  for (size_t i = 0; i < poly.size(); ++i) {
    Vec2 a = poly[i], b = poly[(i + 1) % poly.size()];
    double da = dot(n, a) - c, db = dot(n, b) - c;
    if (da <= 0) out.push_back(a);
    if ((da < 0 && db > 0) || (da > 0 && db < 0)) out.push_back(a + (b - a) * (da / (da - db)));
  }
  return out;
}

// A stable pseudo-random number in [0, 1) from integers (per-cell scenery).
double hash01(uint64_t a, uint64_t b) {
  return (derive_seed(a, b) >> 11) * 0x1.0p-53;
}

class Builder {
 public:
  Builder(const Map& map, const SensorWorldOptions& options) : map_(map), options_(options) {
    Bounds b = map_bounds();
    if (!b.valid()) b.extend(Vec2{0, 0});
    w_.origin = {std::floor((b.min_x - kMargin) / w_.cell_size) * w_.cell_size,
                 std::floor((b.min_y - kMargin) / w_.cell_size) * w_.cell_size};
    w_.nx = static_cast<int>(std::ceil((b.max_x + kMargin - w_.origin.x) / w_.cell_size));
    w_.ny = static_cast<int>(std::ceil((b.max_y + kMargin - w_.origin.y) / w_.cell_size));
    require(int64_t(w_.nx) * w_.ny <= 50'000'000, "map '{}': {} x {} m is too large for the sensor world",
            map.name, b.max_x - b.min_x, b.max_y - b.min_y);
    cell_triangles_.resize(size_t(w_.nx) * w_.ny);
    cell_solids_.resize(cell_triangles_.size());
    for (const Lane& l : map_.lanes) lanes_[l.id] = &l;
    for (const Roadblock& r : map_.roadblocks) roadblocks_[r.id] = &r;
    for (const RoadblockConnector& r : map_.roadblock_connectors) rb_connectors_[r.id] = &r;
  }

  std::shared_ptr<const SensorWorld> build() {
    add_roads();
    for (const MapArea& a : map_.carpark_areas) add_flat(a.polygon, kCarparkZ, Material::carpark);
    for (const MapArea& a : map_.walkways) add_walkway(a.polygon);
    for (const MapArea& a : map_.crosswalks) add_zebra(a.polygon);
    for (const StopLine& s : map_.stop_lines) add_flat(s.polygon, kMarkingZ, Material::marking_white);
    for (const Boundary& b : map_.boundaries) add_boundary(b);
    add_signals();
    if (options_.scenery) add_scenery();
    return finish();
  }

 private:
  // Bounds of everything drawn; a non-finite coordinate (a damaged imported map) is an error.
  Bounds map_bounds() const {
    Bounds b;
    auto extend = [&](const std::vector<Vec2>& points, const char* what, MapId id) {
      for (Vec2 p : points) {
        require(std::isfinite(p.x) && std::isfinite(p.y), "map '{}': {} {} has a non-finite coordinate", map_.name,
                what, id);
        b.extend(p);
      }
    };
    for (const auto& o : map_.lanes) extend(o.polygon, to_string(MapLayer::lane), o.id);
    for (const auto& o : map_.lanes) extend(o.baseline.points(), to_string(MapLayer::lane), o.id);
    for (const auto& o : map_.lane_connectors) extend(o.polygon, to_string(MapLayer::lane_connector), o.id);
    for (const auto& o : map_.lane_connectors) extend(o.baseline.points(), to_string(MapLayer::lane_connector), o.id);
    for (const auto& o : map_.roadblocks) extend(o.polygon, to_string(MapLayer::roadblock), o.id);
    for (const auto& o : map_.roadblock_connectors) extend(o.polygon, to_string(MapLayer::roadblock_connector), o.id);
    for (const auto& o : map_.intersections) extend(o.polygon, to_string(MapLayer::intersection), o.id);
    for (const auto& o : map_.crosswalks) extend(o.polygon, to_string(MapLayer::crosswalk), o.id);
    for (const auto& o : map_.walkways) extend(o.polygon, to_string(MapLayer::walkway), o.id);
    for (const auto& o : map_.carpark_areas) extend(o.polygon, to_string(MapLayer::carpark_area), o.id);
    for (const auto& o : map_.stop_lines) extend(o.polygon, to_string(MapLayer::stop_line), o.id);
    for (const auto& o : map_.boundaries) extend(o.line.points(), "boundary", o.id);
    return b;
  }

  int cell_of(Vec2 p) const {
    int ix = std::clamp(w_.cell_x(p.x), 0, w_.nx - 1), iy = std::clamp(w_.cell_y(p.y), 0, w_.ny - 1);
    return iy * w_.nx + ix;
  }

  void push_triangle(int cell, Vec3 a, Vec3 b, Vec3 c, Material m) {
    cell_triangles_[cell].push_back(static_cast<uint32_t>(w_.triangles.size()));
    w_.triangles.push_back({{a, b, c}, m});
  }

  // A horizontal triangle at height z, cut along cell borders so each piece lies in one cell.
  void add_flat_triangle(const Tri2& t, double z, Material m) {
    double lo_x = std::min({t[0].x, t[1].x, t[2].x}), hi_x = std::max({t[0].x, t[1].x, t[2].x});
    double lo_y = std::min({t[0].y, t[1].y, t[2].y}), hi_y = std::max({t[0].y, t[1].y, t[2].y});
    int x0 = std::max(w_.cell_x(lo_x), 0), x1 = std::min(w_.cell_x(hi_x), w_.nx - 1);
    int y0 = std::max(w_.cell_y(lo_y), 0), y1 = std::min(w_.cell_y(hi_y), w_.ny - 1);
    for (int iy = y0; iy <= y1; ++iy)
      for (int ix = x0; ix <= x1; ++ix) {
        double cx0 = w_.origin.x + ix * w_.cell_size, cy0 = w_.origin.y + iy * w_.cell_size;
        std::vector<Vec2> piece{t[0], t[1], t[2]};
        piece = clip(piece, {1, 0}, cx0 + w_.cell_size);
        piece = clip(piece, {-1, 0}, -cx0);
        piece = clip(piece, {0, 1}, cy0 + w_.cell_size);
        piece = clip(piece, {0, -1}, -cy0);
        for (size_t k = 1; k + 1 < piece.size(); ++k) {
          Vec2 a = piece[0], b = piece[k], c = piece[k + 1];
          if (std::abs(cross(b - a, c - a)) < 1e-8) continue;
          push_triangle(iy * w_.nx + ix, {a.x, a.y, z}, {b.x, b.y, z}, {c.x, c.y, z}, m);
        }
      }
  }

  void add_flat(const Ring& ring, double z, Material m) {
    for (const Tri2& t : triangulate(ring)) add_flat_triangle(t, z, m);
  }

  // A vertical wall over segment a-b from z0 to z1.
  void add_wall(Vec2 a, Vec2 b, double z0, double z1, Material m) {
    int pieces = std::max(1, static_cast<int>(std::ceil(distance(a, b) / kWallPiece)));
    for (int k = 0; k < pieces; ++k) {
      Vec2 p = a + (b - a) * (double(k) / pieces), q = a + (b - a) * (double(k + 1) / pieces);
      int cell = cell_of((p + q) * 0.5);
      push_triangle(cell, {p.x, p.y, z0}, {q.x, q.y, z0}, {q.x, q.y, z1}, m);
      push_triangle(cell, {p.x, p.y, z0}, {q.x, q.y, z1}, {p.x, p.y, z1}, m);
    }
  }

  // The band between two offsets (metres to the left, negative right) of a polyline.
  void add_strip(const Polyline& input, double left, double right, double z, Material m) {
    Polyline line = simplify(input);
    if (line.size() < 2) return;
    Polyline a = line.offset(left), b = line.offset(right);
    for (size_t i = 0; i + 1 < line.size(); ++i) {
      add_flat_triangle({b.points()[i], b.points()[i + 1], a.points()[i + 1]}, z, m);
      add_flat_triangle({b.points()[i], a.points()[i + 1], a.points()[i]}, z, m);
    }
  }

  void add_solid(const OrientedBox& box, double z0, double z1, Material m) {
    cell_solids_[cell_of(box.center.position())].push_back(static_cast<uint32_t>(w_.solids.size()));
    w_.solids.push_back({box, z0, z1, m});
    w_.max_solid_radius = std::max(w_.max_solid_radius, 0.5 * std::hypot(box.length, box.width));
  }

  // Roadblocks, roadblock connectors and intersections cover the road; lanes and lane connectors
  // only where their group has no polygon of its own (imported maps are not always complete).
  void add_roads() {
    for (const Roadblock& r : map_.roadblocks) add_flat(r.polygon, kRoadZ, Material::road);
    for (const RoadblockConnector& r : map_.roadblock_connectors) add_flat(r.polygon, kRoadZ, Material::road);
    for (const MapArea& a : map_.intersections) add_flat(a.polygon, kRoadZ, Material::road);
    for (const Lane& l : map_.lanes) {
      auto it = roadblocks_.find(l.roadblock_id);
      if (it == roadblocks_.end() || it->second->polygon.size() < 3) add_flat(l.polygon, kRoadZ, Material::road);
    }
    for (const LaneConnector& c : map_.lane_connectors) {
      auto it = rb_connectors_.find(c.roadblock_connector_id);
      if (it == rb_connectors_.end() || it->second->polygon.size() < 3) add_flat(c.polygon, kRoadZ, Material::road);
    }
  }

  // Pavement raised by SensorWorld::kRaisedHeight, with its side walls.
  void add_walkway(const Ring& polygon) {
    Ring ring = clean_ring(polygon);
    if (ring.size() < 3) return;
    add_flat(ring, SensorWorld::kRaisedHeight, Material::walkway);
    for (size_t i = 0; i < ring.size(); ++i)
      add_wall(ring[i], ring[(i + 1) % ring.size()], 0, SensorWorld::kRaisedHeight, Material::kerb);
  }

  // Zebra bars 0.6 m wide every 1.2 m along the crosswalk's long axis (its longest edge), clipped to
  // the polygon.
  void add_zebra(const Ring& polygon) {
    Ring ring = clean_ring(polygon);
    if (ring.size() < 3) return;
    Vec2 axis{1, 0};
    double longest = 0;
    for (size_t i = 0; i < ring.size(); ++i) {
      Vec2 e = ring[(i + 1) % ring.size()] - ring[i];
      if (e.norm() > longest) longest = e.norm(), axis = e.normalized();
    }
    double lo = 1e300, hi = -1e300;
    for (Vec2 p : ring) lo = std::min(lo, dot(axis, p)), hi = std::max(hi, dot(axis, p));
    constexpr double kBar = 0.6, kPeriod = 1.2;
    int bars = static_cast<int>(std::floor((hi - lo - kBar) / kPeriod)) + 1;
    double start = lo + 0.5 * (hi - lo - (bars - 1) * kPeriod - kBar);  // centred pattern
    for (const Tri2& t : triangulate(ring))
      for (int k = 0; k < bars; ++k) {
        double s = start + k * kPeriod;
        std::vector<Vec2> bar = clip({t[0], t[1], t[2]}, axis, s + kBar);
        bar = clip(bar, -axis, -s);
        for (size_t i = 1; i + 1 < bar.size(); ++i)
          add_flat_triangle({bar[0], bar[i], bar[i + 1]}, kMarkingZ, Material::marking_white);
      }
  }

  // Painted lines; road edges become kerbs on the side away from the road.
  void add_boundary(const Boundary& b) {
    const Polyline& line = b.line;
    if (line.size() < 2 || line.length() < 1e-3) return;
    const double w = kMarkingWidth;
    switch (b.type) {
      case BoundaryType::lane_solid:
        add_strip(line, w / 2, -w / 2, kMarkingZ, Material::marking_white);
        break;
      case BoundaryType::center_double:
        add_strip(line, 1.5 * w, 0.5 * w, kMarkingZ, Material::marking_yellow);
        add_strip(line, -0.5 * w, -1.5 * w, kMarkingZ, Material::marking_yellow);
        break;
      case BoundaryType::lane_dashed:
        for (double s = 0; s < line.length(); s += kDashPeriod)
          add_strip(line.slice(s, std::min(s + kDashLength, line.length())), w / 2, -w / 2, kMarkingZ,
                    Material::marking_white);
        break;
      case BoundaryType::road_edge:
        add_kerb(line);
        break;
    }
  }

  bool on_road(Vec2 p) const {
    for (uint32_t t : cell_triangles_[cell_of(p)]) {
      const auto& tri = w_.triangles[t];
      if (tri.material != Material::road) continue;
      Vec2 a{tri.v[0].x, tri.v[0].y}, b{tri.v[1].x, tri.v[1].y}, c{tri.v[2].x, tri.v[2].y};
      if (cross(b - a, c - a) < 0) std::swap(b, c);
      if (inside_triangle(p, a, b, c)) return true;
    }
    return false;
  }

  // +1 when the road lies to the left of the line, -1 to the right, 0 when neither side is road.
  int road_side(const Polyline& line) const {
    int votes = 0;
    for (double f : {0.25, 0.5, 0.75}) {
      SE2 pose = line.pose_at(f * line.length());
      votes += on_road(pose.apply({0, 0.6})) - on_road(pose.apply({0, -0.6}));
    }
    return (votes > 0) - (votes < 0);
  }

  // A kerb stone band from the edge line outwards (centred on it when neither side is road), its
  // road-facing wall, and street lamps beyond it every 30 m.
  void add_kerb(const Polyline& input) {
    Polyline line = simplify(input);
    int side = road_side(line);
    double inner = side == 0 ? kKerbWidth / 2 : 0.0, outer = side == 0 ? -kKerbWidth / 2 : -side * kKerbWidth;
    add_strip(line, inner, outer, SensorWorld::kRaisedHeight, Material::kerb);
    for (size_t i = 0; i + 1 < line.size(); ++i)
      add_wall(line.points()[i], line.points()[i + 1], 0, SensorWorld::kRaisedHeight, Material::kerb);
    if (side == 0 || !options_.scenery) return;
    for (double s = 15; s < line.length() - 5; s += 30) {
      SE2 pose = line.pose_at(s);
      Vec2 p = pose.apply({0, -side * 1.0});
      if (on_road(p)) continue;
      add_solid({SE2(p, pose.heading), 0.18, 0.18}, 0, 7.0, Material::pole);
    }
  }

  // Traffic signals at the far side of each signalised approach (so a car waiting at the stop line
  // still sees them): one head per lane connector over its lane, offset sideways by turn direction, hung
  // from an arm on a pole beyond the approach's right edge.
  void add_signals() {
    std::unordered_map<MapId, std::vector<const LaneConnector*>> approaches;
    std::vector<MapId> order;  // first-seen order keeps the build deterministic
    for (const LaneConnector& c : map_.lane_connectors) {
      if (!c.has_traffic_light || c.baseline.size() < 2) continue;
      auto lane = lanes_.find(c.exit_lane);
      MapId key = lane != lanes_.end() && lane->second->roadblock_id != kNoId ? lane->second->roadblock_id
                                                                             : -2 - c.exit_lane;
      if (!approaches.count(key)) order.push_back(key);
      approaches[key].push_back(&c);
    }
    for (MapId key : order) add_signal_group(key, approaches[key]);
  }

  void add_signal_group(MapId roadblock_id, const std::vector<const LaneConnector*>& connectors) {
    constexpr double kHeadZ = 5.3, kArmZ = 5.95;
    const Polyline& first = connectors.front()->baseline;
    SE2 frame(first.front(), first.heading_at(0));
    // Just beyond the farthest point any movement of the approach reaches: over the departing
    // lanes of a 4-way junction, past the far kerb of the crossing road at a T.
    double far = 0;
    for (const LaneConnector* c : connectors)
      for (Vec2 p : c->baseline.points()) far = std::max(far, frame.to_local(p).x);
    far = std::min(far, 45.0) + 2.0;
    double left_most = -1e300, right_most = 1e300;
    for (const LaneConnector* c : connectors) {
      double turn_offset = c->turn == TurnType::left ? 0.45 : c->turn == TurnType::right ? -0.45
                           : c->turn == TurnType::u_turn ? 0.9 : 0.0;
      double lateral = frame.to_local(c->baseline.front()).y + turn_offset;
      Vec2 p = frame.apply({far, lateral});
      w_.signal_heads.push_back({c->id, {p.x, p.y, kHeadZ}, wrap_angle(frame.heading + M_PI)});
      add_solid({SE2(p, frame.heading), SensorWorld::kHousingDepth, SensorWorld::kHousingWidth},
                kHeadZ - SensorWorld::kHousingHeight / 2, kHeadZ + SensorWorld::kHousingHeight / 2,
                Material::signal_housing);
      left_most = std::max(left_most, lateral), right_most = std::min(right_most, lateral);
    }
    // The road's right edge: the rightmost lane centre of the approach plus half a lane.
    if (auto rb = roadblocks_.find(roadblock_id); rb != roadblocks_.end())
      for (MapId id : rb->second->lane_ids)
        if (auto lane = lanes_.find(id); lane != lanes_.end() && !lane->second->baseline.empty())
          right_most = std::min(right_most, frame.to_local(lane->second->baseline.back()).y);
    double pole_y = right_most - 2.75;
    add_solid({frame * SE2(far, pole_y, 0), 0.25, 0.25}, 0, kArmZ + 0.15, Material::pole);
    double arm_end = left_most + 0.3;
    add_solid({frame * SE2(far, 0.5 * (pole_y + arm_end), M_PI / 2), arm_end - pole_y, 0.15}, kArmZ, kArmZ + 0.15,
              Material::pole);
  }

  // Buildings and trees on cells at least one cell away from anything the map paints.
  void add_scenery() {
    auto occupied = [&](int ix, int iy) {
      return w_.cell_valid(ix, iy) && !cell_triangles_[size_t(iy) * w_.nx + ix].empty();
    };
    uint64_t seed = hash_string(map_.name);
    const double c = w_.cell_size;
    for (int iy = 0; iy < w_.ny; ++iy)
      for (int ix = 0; ix < w_.nx; ++ix) {
        bool free = true;
        for (int dy = -1; dy <= 1 && free; ++dy)
          for (int dx = -1; dx <= 1 && free; ++dx) free = !occupied(ix + dx, iy + dy);
        if (!free) continue;
        uint64_t cell = uint64_t(iy) * w_.nx + ix;
        double kind = hash01(seed, cell * 8), a = hash01(seed, cell * 8 + 1), b = hash01(seed, cell * 8 + 2);
        double h = hash01(seed, cell * 8 + 3);
        Vec2 centre{w_.origin.x + (ix + 0.5) * c, w_.origin.y + (iy + 0.5) * c};
        if (kind < 0.3) {
          OrientedBox box{SE2(centre, 0), c * (0.6 + 0.35 * a), c * (0.6 + 0.35 * b)};
          double top = 4 + 14 * h * h;
          add_solid(box, 0, top, Material::building);
          add_solid({box.center, box.length + 0.3, box.width + 0.3}, top, top + 0.4, Material::roof);
        } else if (kind < 0.5) {
          Vec2 p = centre + Vec2{(a - 0.5) * 0.5 * c, (b - 0.5) * 0.5 * c};
          double crown = 2.5 + 2 * h;
          add_solid({SE2(p, 0), 0.35, 0.35}, 0, 2.5, Material::trunk);
          add_solid({SE2(p, a * M_PI), crown, crown}, 2.0, 3.0 + crown, Material::foliage);
        }
      }
  }

  std::shared_ptr<const SensorWorld> finish() {
    auto compress = [](const std::vector<std::vector<uint32_t>>& lists, std::vector<uint32_t>& start,
                       std::vector<uint32_t>& items) {
      start.assign(1, 0);
      for (const auto& l : lists) {
        items.insert(items.end(), l.begin(), l.end());
        start.push_back(static_cast<uint32_t>(items.size()));
      }
    };
    std::vector<std::vector<uint32_t>> surfaces(cell_triangles_.size());
    for (size_t cell = 0; cell < cell_triangles_.size(); ++cell) {
      for (uint32_t t : cell_triangles_[cell]) {
        const auto& v = w_.triangles[t].v;
        if (v[0].z == v[1].z && v[1].z == v[2].z) surfaces[cell].push_back(t);
      }
      std::stable_sort(surfaces[cell].begin(), surfaces[cell].end(), [&](uint32_t a, uint32_t b) {
        return surface_rank(w_.triangles[a].material) < surface_rank(w_.triangles[b].material);
      });
    }
    compress(cell_triangles_, w_.triangle_start, w_.triangle_items);
    compress(cell_solids_, w_.solid_start, w_.solid_items);
    compress(surfaces, w_.surface_start, w_.surface_items);
    return std::make_shared<const SensorWorld>(std::move(w_));
  }

  const Map& map_;
  const SensorWorldOptions options_;
  SensorWorld w_;
  std::vector<std::vector<uint32_t>> cell_triangles_, cell_solids_;
  std::unordered_map<MapId, const Lane*> lanes_;
  std::unordered_map<MapId, const Roadblock*> roadblocks_;
  std::unordered_map<MapId, const RoadblockConnector*> rb_connectors_;
};

}  // namespace

int SensorWorld::cell_x(double wx) const { return static_cast<int>(std::floor((wx - origin.x) / cell_size)); }
int SensorWorld::cell_y(double wy) const { return static_cast<int>(std::floor((wy - origin.y) / cell_size)); }

SensorWorld::Surface SensorWorld::surface_at(Vec2 p) const {
  int ix = cell_x(p.x), iy = cell_y(p.y);
  if (!cell_valid(ix, iy)) return {};
  size_t cell = size_t(iy) * nx + ix;
  for (uint32_t k = surface_start[cell]; k < surface_start[cell + 1]; ++k) {
    const Triangle& t = triangles[surface_items[k]];
    Vec2 a{t.v[0].x, t.v[0].y}, b{t.v[1].x, t.v[1].y}, c{t.v[2].x, t.v[2].y};
    if (cross(b - a, c - a) < 0) std::swap(b, c);
    if (inside_triangle(p, a, b, c))
      return {t.material, t.material == Material::kerb || t.material == Material::walkway};
  }
  return {};
}

std::shared_ptr<const SensorWorld> build_sensor_world(const Map& map, const SensorWorldOptions& options) {
  return Builder(map, options).build();
}

}  // namespace sgdrive
