// The town's map layers (docs/reference/simworld.md §1; nuPlan's layers, docs/reference/navsim.md
// §11.2) built on the road network of town_layout.cpp: lanes, boundaries and roadblocks per road;
// control, stop lines, crosswalks, lane / roadblock connectors and the intersection polygon per
// junction; car parks and walkways.
#include "simworld/town.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <unordered_map>

#include "geometry/geos.h"
#include "simworld/town_layout.h"

namespace sgdrive {

void read_config(ConfigReader& r, TownConfig& c) {
  r.get("grid_columns", c.grid_columns, 2, 12);
  r.get("grid_rows", c.grid_rows, 2, 12);
  r.get("road_length_min", c.road_length_min, 20.0, 1000.0);
  r.get("road_length_max", c.road_length_max, 20.0, 1000.0);
  r.get("node_jitter", c.node_jitter, 0.0, 30.0);
  r.get("junction_rotation_deg", c.junction_rotation_deg, 0.0, 20.0);
  r.get("arm_skew_deg", c.arm_skew_deg, 0.0, 10.0);
  r.get("junction_margin", c.junction_margin, 3.0, 30.0);
  r.get("drop_road_probability", c.drop_road_probability, 0.0, 1.0);
  r.get("one_way_probability", c.one_way_probability, 0.0, 1.0);
  r.get("curved_road_probability", c.curved_road_probability, 0.0, 1.0);
  r.get("curve_bulge_max", c.curve_bulge_max, 0.0, 0.25);
  r.get("road_min_radius", c.road_min_radius, 15.0, 1e4);
  r.get("lanes_min", c.lanes_min, 1, 3);
  r.get("lanes_max", c.lanes_max, 1, 3);
  r.get("asymmetric_lanes_probability", c.asymmetric_lanes_probability, 0.0, 1.0);
  r.get("lane_width_min", c.lane_width_min, 2.5, 5.0);
  r.get("lane_width_max", c.lane_width_max, 2.5, 5.0);
  r.get("speed_limit_min", c.speed_limit_min, 1.0, 40.0);
  r.get("speed_limit_max", c.speed_limit_max, 1.0, 40.0);
  r.get("comfort_lateral_accel", c.comfort_lateral_accel, 0.5, 10.0);
  r.get("signal_probability_4way", c.signal_probability_4way, 0.0, 1.0);
  r.get("signal_probability_3way", c.signal_probability_3way, 0.0, 1.0);
  r.get("crosswalk_probability_signalised", c.crosswalk_probability_signalised, 0.0, 1.0);
  r.get("crosswalk_probability_unsignalised", c.crosswalk_probability_unsignalised, 0.0, 1.0);
  r.get("crosswalk_width", c.crosswalk_width, 1.0, 10.0);
  r.get("walkway_width", c.walkway_width, 0.5, 10.0);
  r.get("carparks", c.carparks, 0, 50);
  r.get("carpark_length_min", c.carpark_length_min, 5.0, 200.0);
  r.get("carpark_length_max", c.carpark_length_max, 5.0, 200.0);
  r.get("carpark_depth_min", c.carpark_depth_min, 3.0, 60.0);
  r.get("carpark_depth_max", c.carpark_depth_max, 3.0, 60.0);
  std::vector<double> origin{c.origin.x, c.origin.y};
  r.get("origin", origin);
  require(origin.size() == 2 && std::isfinite(origin[0]) && std::isfinite(origin[1]),
          "{}: field 'origin' must be [x, y] with finite numbers", r.where());
  c.origin = {origin[0], origin[1]};
  r.finish();

  auto ordered = [&](double lo, double hi, const char* lo_key, const char* hi_key) {
    require(lo <= hi, "{}: field '{}' ({}) exceeds field '{}' ({})", r.where(), lo_key, lo, hi_key, hi);
  };
  ordered(c.road_length_min, c.road_length_max, "road_length_min", "road_length_max");
  ordered(c.lanes_min, c.lanes_max, "lanes_min", "lanes_max");
  ordered(c.lane_width_min, c.lane_width_max, "lane_width_min", "lane_width_max");
  ordered(c.speed_limit_min, c.speed_limit_max, "speed_limit_min", "speed_limit_max");
  ordered(c.carpark_length_min, c.carpark_length_max, "carpark_length_min", "carpark_length_max");
  ordered(c.carpark_depth_min, c.carpark_depth_max, "carpark_depth_min", "carpark_depth_max");
  // A 2x2 grid is a single loop: without U-turns its two directions never meet.
  require(c.grid_columns * c.grid_rows >= 6, "{}: fields 'grid_columns' x 'grid_rows' must give at least 6 junctions",
          r.where());
  double shortest = 2 * road_stub_length(c) + 10;
  require(c.road_length_min >= shortest,
          "{}: field 'road_length_min' must be at least {} m (two straight stubs of crosswalk_width + 3 m, plus 10 m)",
          r.where(), shortest);
}

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kConnectorStep = 0.5;      // connector baselines are sampled every <= 0.5 m
constexpr double kStopLineDepth = 0.5;
constexpr double kStopLineGap = 0.5;        // between the stop line and the crosswalk / mouth
constexpr double kCarparkRoadOverlap = 0.5; // car parks reach this far onto the road surface
constexpr double kCarparkJunctionClearance = 0.2;  // car parks keep to the middle 60% of a road
constexpr int kMaxAttempts = 20;

// Right edge, then the left edge backwards: counter-clockwise when both run in the direction of
// travel. Every polygon of the town is such a strip.
Ring strip_ring(const std::vector<Vec2>& right, const std::vector<Vec2>& left) {
  Ring ring(right);
  ring.insert(ring.end(), left.rbegin(), left.rend());
  return ring;
}

Ring strip_ring(const Polyline& center, double right_offset, double left_offset) {
  return strip_ring(center.offset(right_offset).points(), center.offset(left_offset).points());
}

// A piece of a lane or reference line to build a strip on (see without_short_segments).
Polyline span_of(const Polyline& line, double s0, double s1) {
  return without_short_segments(line.slice(s0, s1), 0.3);
}

std::vector<Vec2> reversed(const Polyline& line) { return line.reversed().points(); }

// Counter-clockwise convex hull (Andrew's monotone chain). Nearly coincident points (a lane
// corner and the connector corner computed on it) and nearly collinear ones (connector ends on a
// road mouth) are dropped, so the hull does not depend on rounding far from (0, 0).
Ring convex_hull(std::vector<Vec2> points) {
  auto turns_left = [](Vec2 o, Vec2 a, Vec2 b) {
    constexpr double kSamePoint = 1e-6;  // m
    Vec2 u = a - o, v = b - a;
    if (u.norm() < kSamePoint || v.norm() < kSamePoint) return false;
    return cross(u, v) > 1e-6 * u.norm() * v.norm();
  };
  std::sort(points.begin(), points.end(), [](Vec2 a, Vec2 b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
  points.erase(std::unique(points.begin(), points.end()), points.end());
  if (points.size() < 3) return points;
  Ring hull(2 * points.size());
  size_t k = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    while (k >= 2 && !turns_left(hull[k - 2], hull[k - 1], points[i])) --k;
    hull[k++] = points[i];
  }
  for (size_t i = points.size() - 1, lower = k + 1; i-- > 0;) {
    while (k >= lower && !turns_left(hull[k - 2], hull[k - 1], points[i])) --k;
    hull[k++] = points[i];
  }
  hull.resize(k - 1);
  return hull;
}

// A cubic Bézier from the exit lane's end to the entry lane's start, tangent to both. The control
// arms (0.45 of the chord) keep the curvature at the ends low, so the first and last 0.5 m chords
// stay within ~1° of the lane headings.
struct Bezier {
  Vec2 p0, p1, p2, p3;
  Vec2 point(double u) const {
    double v = 1 - u;
    return p0 * (v * v * v) + p1 * (3 * v * v * u) + p2 * (3 * v * u * u) + p3 * (u * u * u);
  }
  Vec2 velocity(double u) const {
    double v = 1 - u;
    return (p1 - p0) * (3 * v * v) + (p2 - p1) * (6 * v * u) + (p3 - p2) * (3 * u * u);
  }
  Vec2 acceleration(double u) const { return (p2 - p1 * 2 + p0) * (6 * (1 - u)) + (p3 - p2 * 2 + p1) * (6 * u); }
  double curvature(double u) const {
    Vec2 d = velocity(u);
    return std::abs(cross(d, acceleration(u))) / std::pow(d.norm(), 3);
  }
};

struct ConnectorShape {
  Polyline baseline;
  std::vector<Vec2> left, right;  // polygon edges in the direction of travel
  double max_curvature = 0;
};

// Sampled every <= 0.5 m by arc length; the width blends linearly from the exit lane's to the
// entry lane's, with normals from the curve's exact tangent so the ends meet the lane polygons.
ConnectorShape connector_shape(const Polyline& from, double from_width, const Polyline& to, double to_width) {
  Vec2 p0 = from.back(), p3 = to.front();
  double arm = 0.45 * distance(p0, p3);
  Bezier curve{p0, p0 + unit(from.heading_at(from.length())) * arm, p3 - unit(to.heading_at(0)) * arm, p3};
  constexpr int kTable = 256;  // arc length table over the curve parameter
  std::vector<double> s(kTable + 1, 0.0);
  for (int i = 1; i <= kTable; ++i) s[i] = s[i - 1] + distance(curve.point((i - 1.0) / kTable), curve.point(double(i) / kTable));
  int n = std::max(2, int(std::ceil(s[kTable] / kConnectorStep)));
  ConnectorShape shape;
  std::vector<Vec2> points;
  for (int k = 0, i = 0; k <= n; ++k) {
    double target = s[kTable] * k / n;
    while (i < kTable - 1 && s[i + 1] < target) ++i;
    double u = k == n ? 1.0 : (i + std::clamp((target - s[i]) / (s[i + 1] - s[i]), 0.0, 1.0)) / kTable;
    Vec2 p = k == 0 ? p0 : k == n ? p3 : curve.point(u);
    Vec2 normal = curve.velocity(u).normalized().perp();
    double half_width = 0.5 * (from_width + (to_width - from_width) * k / n);
    points.push_back(p);
    shape.left.push_back(p + normal * half_width);
    shape.right.push_back(p - normal * half_width);
    shape.max_curvature = std::max(shape.max_curvature, curve.curvature(u));
  }
  shape.baseline = Polyline(std::move(points));
  return shape;
}

TurnType turn_type(double incoming_heading, double outgoing_heading) {
  double change = wrap_angle(outgoing_heading - incoming_heading);
  if (std::abs(change) < kPi / 4) return TurnType::straight;
  return change > 0 ? TurnType::left : TurnType::right;
}

// Lane index pairs joining lanes [a0, a1] to lanes [b0, b1] monotonically (no crossings), every
// lane of both ranges used at least once (merges and splits fan out).
std::vector<std::pair<int, int>> pair_lanes(int a0, int a1, int b0, int b1) {
  int na = a1 - a0 + 1, nb = b1 - b0 + 1, m = std::max(na, nb);
  std::vector<std::pair<int, int>> pairs;
  for (int k = 0; k < m; ++k) {
    double f = m == 1 ? 0.0 : double(k) / (m - 1);
    pairs.emplace_back(a0 + int(std::lround(f * (na - 1))), b0 + int(std::lround(f * (nb - 1))));
  }
  return pairs;
}

struct JunctionControl {
  bool signalised = false;
  std::vector<bool> crosswalk;                       // per arm
  std::vector<std::optional<StopLineType>> stop;    // per arm
};

// The connectors of one movement through a junction: lane index pairs (exit lane in the incoming
// roadblock, entry lane in the outgoing one) from arm in_arm to arm out_arm.
struct Movement {
  int in_arm = 0, out_arm = 0;
  TurnType turn = TurnType::straight;
  std::vector<std::pair<int, int>> pairs;
};

// What the builder remembers about a road while the junctions are built.
struct RoadLayers {
  std::vector<Polyline> edges;       // lateral lines, right road edge (0) ... left road edge (lanes)
  std::vector<MapId> boundaries;     // one per edge
  MapId forward_roadblock = kNoId, backward_roadblock = kNoId;
  std::vector<MapId> forward_lanes, backward_lanes;  // by lane_index
};

class TownBuilder {
 public:
  TownBuilder(const TownConfig& config, const TownLayout& layout, Rng& rng, Map& map)
      : config_(config), layout_(layout), rng_(rng), map_(map) {}

  // False when the lane graph cannot be made strongly connected (the caller retries another draw).
  bool build() {
    for (size_t r = 0; r < layout_.roads.size(); ++r) build_road(int(r));
    for (const TownNode& node : layout_.nodes) {
      controls_.push_back(decide_control(node));
      for (size_t a = 0; a < node.arms.size(); ++a)
        if (controls_.back().crosswalk[a]) add_crosswalk(node.arms[a]);
      add_stop_lines(node, controls_.back());
      movements_.push_back(plan_movements(node));
    }
    if (!connect_lane_graph()) return false;
    for (size_t n = 0; n < layout_.nodes.size(); ++n) build_junction(int(n));
    build_carparks();
    build_walkways();
    return true;
  }

 private:
  MapId new_id() { return next_id_++; }

  const std::vector<MapId>& incoming_lanes(const TownArm& arm) const {
    return arm.at_road_start ? roads_[arm.road].backward_lanes : roads_[arm.road].forward_lanes;
  }
  const std::vector<MapId>& outgoing_lanes(const TownArm& arm) const {
    return arm.at_road_start ? roads_[arm.road].forward_lanes : roads_[arm.road].backward_lanes;
  }
  MapId incoming_roadblock(const TownArm& arm) const {
    return arm.at_road_start ? roads_[arm.road].backward_roadblock : roads_[arm.road].forward_roadblock;
  }
  MapId outgoing_roadblock(const TownArm& arm) const {
    return arm.at_road_start ? roads_[arm.road].forward_roadblock : roads_[arm.road].backward_roadblock;
  }
  const Lane& lane(MapId id) const { return map_.lanes[lane_slot_.at(id)]; }
  double lane_width(MapId id) const { return layout_.roads[lane_road_.at(id)].lane_width; }

  void build_road(int r);
  void add_lanes(int r, bool forward);
  JunctionControl decide_control(const TownNode& node);
  void add_crosswalk(const TownArm& arm);
  void add_stop_lines(const TownNode& node, const JunctionControl& control);
  std::vector<Movement> plan_movements(const TownNode& node) const;
  int lane_slot(const TownNode& node, const Movement& m, std::pair<int, int> pair, bool entry) const;
  bool connect_lane_graph();
  void build_junction(int n);
  Ring roadside_strip(int r, bool left_side, double s0, double s1, double near, double far) const;
  void build_carparks();
  void build_walkways();

  const TownConfig& config_;
  const TownLayout& layout_;
  Rng& rng_;
  Map& map_;
  MapId next_id_ = 1;
  std::vector<RoadLayers> roads_;
  std::unordered_map<MapId, size_t> lane_slot_;  // lane id -> index in map_.lanes
  std::unordered_map<MapId, int> lane_road_;     // lane id -> road
  std::unordered_map<MapId, MapId> stop_line_of_lane_;
  std::vector<JunctionControl> controls_;         // per node
  std::vector<std::vector<Movement>> movements_;  // per node
  // Spans [s0, s1] of each road side taken by car parks: (road, left side) -> spans.
  std::map<std::pair<int, bool>, std::vector<std::pair<double, double>>> carpark_spans_;
};

// Cross-section (right-hand traffic): the road is centred on its reference line; forward lanes
// lie right of the divider, backward lanes left of it, lane_index 0 next to the divider.
void TownBuilder::build_road(int r) {
  const TownRoad& road = layout_.roads[r];
  RoadLayers layers;
  const int lanes = road.lanes();
  for (int i = 0; i <= lanes; ++i) {
    layers.edges.push_back(road.reference.offset(-road.half_width() + i * road.lane_width));
    BoundaryType type = i == 0 || i == lanes      ? BoundaryType::road_edge
                        : i == road.lanes_forward ? BoundaryType::center_double
                                                  : BoundaryType::lane_dashed;
    layers.boundaries.push_back(new_id());
    map_.boundaries.push_back({layers.boundaries.back(), type, layers.edges.back()});
  }
  roads_.push_back(std::move(layers));
  if (road.lanes_forward > 0) add_lanes(r, true);
  if (road.lanes_backward > 0) add_lanes(r, false);
}

void TownBuilder::add_lanes(int r, bool forward) {
  const TownRoad& road = layout_.roads[r];
  RoadLayers& layers = roads_[r];
  const int nf = road.lanes_forward, count = forward ? nf : road.lanes_backward;
  const double divider = -road.half_width() + nf * road.lane_width;
  // Edge indices of lane k's left and right edges in its direction of travel.
  auto left_edge = [&](int k) { return forward ? nf - k : nf + k; };
  auto right_edge = [&](int k) { return forward ? nf - k - 1 : nf + k + 1; };
  auto travel_order = [&](int edge) { return forward ? layers.edges[edge].points() : reversed(layers.edges[edge]); };
  Roadblock roadblock;
  roadblock.id = new_id();
  roadblock.polygon = strip_ring(travel_order(right_edge(count - 1)), travel_order(left_edge(0)));
  std::vector<MapId> ids;
  for (int k = 0; k < count; ++k) ids.push_back(new_id());
  for (int k = 0; k < count; ++k) {
    Lane lane;
    lane.id = ids[k];
    lane.roadblock_id = roadblock.id;
    lane.lane_index = k;
    double lateral = divider + (forward ? -1 : 1) * (k + 0.5) * road.lane_width;
    lane.baseline = forward ? road.reference.offset(lateral) : road.reference.offset(lateral).reversed();
    lane.polygon = strip_ring(travel_order(right_edge(k)), travel_order(left_edge(k)));
    lane.speed_limit_mps = road.speed_limit;
    lane.left_neighbor = k > 0 ? ids[k - 1] : kNoId;
    lane.right_neighbor = k + 1 < count ? ids[k + 1] : kNoId;
    lane.left_boundary = layers.boundaries[left_edge(k)];
    lane.right_boundary = layers.boundaries[right_edge(k)];
    lane_slot_[lane.id] = map_.lanes.size();
    lane_road_[lane.id] = r;
    map_.lanes.push_back(std::move(lane));
  }
  (forward ? layers.forward_lanes : layers.backward_lanes) = ids;
  (forward ? layers.forward_roadblock : layers.backward_roadblock) = roadblock.id;
  map_.roadblocks.push_back(std::move(roadblock));
}

JunctionControl TownBuilder::decide_control(const TownNode& node) {
  const int arms = int(node.arms.size());
  JunctionControl control;
  if (arms == 4) control.signalised = rng_.bernoulli(config_.signal_probability_4way);
  if (arms == 3) control.signalised = rng_.bernoulli(config_.signal_probability_3way);
  // The stem of a T: the arm left over when the other two are the most nearly opposite pair.
  int stem = -1;
  double best_opposition = -1;
  for (int i = 0; arms == 3 && i < 3; ++i) {
    double opposition = std::abs(wrap_angle(node.arms[(i + 1) % 3].angle - node.arms[(i + 2) % 3].angle));
    if (opposition > best_opposition) best_opposition = opposition, stem = i;
  }
  double crosswalk_probability = control.signalised ? config_.crosswalk_probability_signalised
                                                    : config_.crosswalk_probability_unsignalised;
  for (int a = 0; a < arms; ++a) {
    control.crosswalk.push_back(arms >= 3 && rng_.bernoulli(crosswalk_probability));
    std::optional<StopLineType> stop;
    if (control.signalised) stop = StopLineType::traffic_light;
    else if (arms == 4) stop = StopLineType::stop_sign;  // all-way stop
    else if (a == stem) stop = rng_.bernoulli(0.5) ? StopLineType::stop_sign : StopLineType::yield;
    control.stop.push_back(stop);
  }
  return control;
}

void TownBuilder::add_crosswalk(const TownArm& arm) {
  const TownRoad& road = layout_.roads[arm.road];
  const double length = road.reference.length(), width = config_.crosswalk_width;
  Polyline span = arm.at_road_start ? span_of(road.reference, 0, width) : span_of(road.reference, length - width, length);
  map_.crosswalks.push_back({new_id(), strip_ring(span, -road.half_width(), road.half_width())});
}

void TownBuilder::add_stop_lines(const TownNode& node, const JunctionControl& control) {
  for (size_t a = 0; a < node.arms.size(); ++a) {
    if (!control.stop[a]) continue;
    double gap = kStopLineGap + (control.crosswalk[a] ? config_.crosswalk_width : 0.0);
    for (MapId id : incoming_lanes(node.arms[a])) {
      const Polyline& baseline = lane(id).baseline;
      double end = baseline.length() - gap, half_width = 0.5 * lane_width(id);
      StopLine line{new_id(), *control.stop[a],
                    strip_ring(span_of(baseline, end - kStopLineDepth, end), -half_width, half_width)};
      stop_line_of_lane_[id] = line.id;
      map_.stop_lines.push_back(std::move(line));
    }
  }
}

// Every movement (no U-turns) between the arms. With a straight movement every lane goes
// straight, the leftmost also turns left and the rightmost right; without one (T stems, bends)
// the left half turns left and the right half right (the middle lane of three does both); a lone
// movement takes every lane.
std::vector<Movement> TownBuilder::plan_movements(const TownNode& node) const {
  const int arms = int(node.arms.size());
  std::vector<Movement> movements;
  for (int i = 0; i < arms; ++i) {
    const int na = int(incoming_lanes(node.arms[i]).size());
    if (na == 0) continue;
    size_t first = movements.size();
    for (int j = 0; j < arms; ++j)
      if (j != i && !outgoing_lanes(node.arms[j]).empty())
        movements.push_back({i, j, turn_type(node.arms[i].angle + kPi, node.arms[j].angle), {}});
    auto has = [&](TurnType t) {
      return std::any_of(movements.begin() + first, movements.end(), [t](const Movement& m) { return m.turn == t; });
    };
    const bool straight = has(TurnType::straight), left = has(TurnType::left), right = has(TurnType::right);
    for (size_t k = first; k < movements.size(); ++k) {
      Movement& m = movements[k];
      const int nb = int(outgoing_lanes(node.arms[m.out_arm]).size());
      int a0 = 0, a1 = na - 1;
      if (m.turn == TurnType::left) a1 = straight ? 0 : right ? (na + 1) / 2 - 1 : na - 1;
      if (m.turn == TurnType::right) a0 = straight ? na - 1 : left ? na / 2 : 0;
      const int used = std::min(a1 - a0 + 1, nb);
      int b0 = 0, b1 = nb - 1;
      if (m.turn == TurnType::left) b1 = used - 1;
      if (m.turn == TurnType::right) b0 = nb - used;
      m.pairs = pair_lanes(a0, a1, b0, b1);
    }
  }
  return movements;
}

int TownBuilder::lane_slot(const TownNode& node, const Movement& m, std::pair<int, int> pair, bool entry) const {
  return int(entry ? lane_slot_.at(outgoing_lanes(node.arms[m.out_arm])[pair.second])
                   : lane_slot_.at(incoming_lanes(node.arms[m.in_arm])[pair.first]));
}

// The realistic lane choices above can trap lanes: on a multi-lane ring road whose turns all go
// one way, the outer lane only ever goes straight and nothing turns into it. Lane changes are no
// edges of the lane graph, so such lanes get extra connectors: while the graph has several strong
// components, a component nothing leaves (else one nothing enters) gets the connector closest to
// an existing one of the same movement (a one-lane shift through the junction where possible).
bool TownBuilder::connect_lane_graph() {
  const size_t lanes = map_.lanes.size();
  for (size_t repairs = 0;; ++repairs) {
    std::vector<std::vector<int>> successors(lanes);
    for (size_t n = 0; n < movements_.size(); ++n)
      for (const Movement& m : movements_[n])
        for (auto pair : m.pairs)
          successors[lane_slot(layout_.nodes[n], m, pair, false)].push_back(lane_slot(layout_.nodes[n], m, pair, true));
    std::vector<int> component = strongly_connected_components(successors);
    const int components = lanes == 0 ? 0 : 1 + *std::max_element(component.begin(), component.end());
    if (components == 1) return true;
    if (components == 0 || repairs > 4 * lanes) return false;
    std::vector<bool> leaves(components, false), entered(components, false);
    for (size_t v = 0; v < lanes; ++v)
      for (int w : successors[v])
        if (component[v] != component[w]) leaves[component[v]] = true, entered[component[w]] = true;

    Movement* best = nullptr;
    std::pair<int, int> best_pair;
    int best_cost = std::numeric_limits<int>::max();
    for (bool from_sink : {true, false}) {
      for (size_t n = 0; n < movements_.size(); ++n) {
        const TownNode& node = layout_.nodes[n];
        for (Movement& m : movements_[n]) {
          const int na = int(incoming_lanes(node.arms[m.in_arm]).size());
          const int nb = int(outgoing_lanes(node.arms[m.out_arm]).size());
          for (int a = 0; a < na; ++a)
            for (int b = 0; b < nb; ++b) {
              int ca = component[lane_slot(node, m, {a, b}, false)], cb = component[lane_slot(node, m, {a, b}, true)];
              if (ca == cb || (from_sink ? leaves[ca] : entered[cb])) continue;
              int cost = std::numeric_limits<int>::max();
              for (auto [a2, b2] : m.pairs) cost = std::min(cost, std::abs(a - a2) + std::abs(b - b2));
              if (cost < best_cost) best_cost = cost, best = &m, best_pair = {a, b};
            }
        }
      }
      if (best) break;
    }
    if (!best) return false;
    best->pairs.push_back(best_pair);
  }
}

void TownBuilder::build_junction(int n) {
  const TownNode& node = layout_.nodes[n];
  const JunctionControl& control = controls_[n];
  const MapId intersection_id = new_id();
  std::vector<Vec2> hull_points;  // road mouths and every connector polygon
  for (const TownArm& arm : node.arms) {
    const RoadLayers& layers = roads_[arm.road];
    for (const Polyline* edge : {&layers.edges.front(), &layers.edges.back()})
      hull_points.push_back(arm.at_road_start ? edge->front() : edge->back());
  }
  for (Movement& m : movements_[n]) {
    const TownArm &in = node.arms[m.in_arm], &out = node.arms[m.out_arm];
    std::vector<std::pair<int, int>>& pairs = m.pairs;
    std::sort(pairs.begin(), pairs.end());
    RoadblockConnector group;
    group.id = new_id();
    group.from_roadblock = incoming_roadblock(in);
    group.to_roadblock = outgoing_roadblock(out);
    group.intersection_id = intersection_id;
    std::vector<Vec2> group_left, group_right;  // the group's outline: outermost connector edges
    for (size_t p = 0; p < pairs.size(); ++p) {
      const MapId from = incoming_lanes(in)[pairs[p].first], to = outgoing_lanes(out)[pairs[p].second];
      ConnectorShape shape = connector_shape(lane(from).baseline, lane_width(from), lane(to).baseline, lane_width(to));
      LaneConnector connector;
      connector.id = new_id();
      connector.roadblock_connector_id = group.id;
      connector.exit_lane = from;
      connector.entry_lane = to;
      connector.polygon = strip_ring(shape.right, shape.left);
      connector.speed_limit_mps =
          std::min({lane(from).speed_limit_mps, lane(to).speed_limit_mps,
                    std::sqrt(config_.comfort_lateral_accel / std::max(shape.max_curvature, 1e-9))});
      // Turns stay slower than any road, however wide the junction.
      if (m.turn != TurnType::straight)
        connector.speed_limit_mps = std::min(connector.speed_limit_mps, 0.9 * config_.speed_limit_min);
      connector.turn = m.turn;
      connector.has_traffic_light = control.signalised;
      if (auto it = stop_line_of_lane_.find(from); it != stop_line_of_lane_.end())
        connector.stop_line_ids.push_back(it->second);
      connector.baseline = std::move(shape.baseline);
      hull_points.insert(hull_points.end(), connector.polygon.begin(), connector.polygon.end());
      if (p == 0) group_left = shape.left;
      if (p + 1 == pairs.size()) group_right = shape.right;
      map_.lane_connectors.push_back(std::move(connector));
    }
    group.polygon = strip_ring(group_right, group_left);
    map_.roadblock_connectors.push_back(std::move(group));
  }
  map_.intersections.push_back({intersection_id, convex_hull(std::move(hull_points))});
}

// The strip beside road r over [s0, s1] from `near` to `far` metres outside its edge (negative:
// onto the road), on its left or right side (relative to the reference direction).
Ring TownBuilder::roadside_strip(int r, bool left_side, double s0, double s1, double near, double far) const {
  const TownRoad& road = layout_.roads[r];
  Polyline span = span_of(road.reference, s0, s1);
  double edge = road.half_width();
  return left_side ? strip_ring(span, edge + near, edge + far) : strip_ring(span, -edge - far, -edge - near);
}

// A few car parks beside road edges, in the middle of a road, skipped where they would touch
// another road, junction, walkway or car park.
void TownBuilder::build_carparks() {
  std::vector<std::pair<int, Ring>> obstacles;  // (road it may touch, or -1; polygon)
  for (size_t r = 0; r < roads_.size(); ++r) {
    for (MapId id : {roads_[r].forward_roadblock, roads_[r].backward_roadblock})
      for (const Roadblock& rb : map_.roadblocks)
        if (rb.id == id) obstacles.emplace_back(int(r), rb.polygon);
    for (bool left : {false, true})
      obstacles.emplace_back(int(r), roadside_strip(int(r), left, 0, layout_.roads[r].reference.length(), 0,
                                                    config_.walkway_width));
  }
  for (const MapArea& area : map_.intersections) obstacles.emplace_back(-1, area.polygon);

  std::vector<std::pair<int, bool>> sides;
  for (size_t r = 0; r < roads_.size(); ++r) sides.emplace_back(int(r), false), sides.emplace_back(int(r), true);
  int placed = 0;
  for (size_t i : shuffled_indices(sides.size(), rng_)) {
    if (placed == config_.carparks) break;
    auto [r, left] = sides[i];
    const double road_length = layout_.roads[r].reference.length();
    const double length = rng_.uniform(config_.carpark_length_min, config_.carpark_length_max);
    const double depth = rng_.uniform(config_.carpark_depth_min, config_.carpark_depth_max);
    const double room = (1 - 2 * kCarparkJunctionClearance) * road_length - length;
    const double s0 = kCarparkJunctionClearance * road_length + rng_.uniform(0, std::max(room, 0.0));
    if (room < 0) continue;
    Ring ring = roadside_strip(r, left, s0, s0 + length, -kCarparkRoadOverlap, depth);
    Bounds bounds = bounds_of(ring);
    Geometry shape = Geometry::polygon(ring);
    bool blocked = std::any_of(obstacles.begin(), obstacles.end(), [&](const auto& obstacle) {
      return obstacle.first != r && bounds.intersects(bounds_of(obstacle.second)) &&
             shape.intersects(Geometry::polygon(obstacle.second));
    });
    if (blocked) continue;
    carpark_spans_[{r, left}].emplace_back(s0, s0 + length);
    obstacles.emplace_back(-1, ring);
    map_.carpark_areas.push_back({new_id(), std::move(ring)});
    ++placed;
  }
}

// Sidewalks along both edges of every road, mouth to mouth, interrupted by car parks.
void TownBuilder::build_walkways() {
  constexpr double kShortest = 1.0;
  constexpr double kCarparkGap = 0.25;  // keeps walkway and car park ends from crossing on curves
  for (size_t r = 0; r < roads_.size(); ++r) {
    const double road_length = layout_.roads[r].reference.length();
    for (bool left : {false, true}) {
      std::vector<std::pair<double, double>> taken = carpark_spans_[{int(r), left}];
      std::sort(taken.begin(), taken.end());
      taken.emplace_back(road_length + kCarparkGap, road_length);
      double s = 0;
      for (auto [s0, s1] : taken) {
        if (s0 - kCarparkGap - s > kShortest)
          map_.walkways.push_back(
              {new_id(), roadside_strip(int(r), left, s, s0 - kCarparkGap, 0, config_.walkway_width)});
        s = s1 + kCarparkGap;
      }
    }
  }
}

}  // namespace

std::shared_ptr<Map> generate_town(const TownConfig& config, uint64_t seed, const std::string& name) {
  for (int attempt = 0; attempt < kMaxAttempts; ++attempt) {
    Rng rng(derive_seed(seed, uint64_t(attempt)));
    std::optional<TownLayout> layout = lay_out_town(config, rng);
    if (!layout) continue;
    auto map = std::make_shared<Map>();
    map->name = name;
    if (!TownBuilder(config, *layout, rng, *map).build()) continue;
    map->finalize();
    return map;
  }
  fail("town '{}': no valid town in {} draws from seed {}; loosen the town config (road_min_radius, node_jitter, "
       "junction_rotation_deg)",
       name, kMaxAttempts, seed);
}

}  // namespace sgdrive
