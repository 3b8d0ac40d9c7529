// The town's road network: which grid edges become roads, which are one-way, how many lanes they
// have, where the junctions sit and the reference line of every road (straight stubs + biarcs).
#include "simworld/town_layout.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

namespace sgdrive {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kReferenceStep = 1.0;  // reference lines are sampled every <= 1 m
constexpr double kMinSegment = 0.3;     // ... and no closer than this

double radians(double degrees) { return degrees * kPi / 180.0; }

struct GridEdge {
  int a = 0, b = 0;   // node indices; a is west of (horizontal) or south of (vertical) b
  bool horizontal = true;
  bool present = true;
  int one_way = 0;    // 0: two-way; +1: only a -> b; -1: only b -> a
};

std::vector<GridEdge> grid_edges(int columns, int rows) {
  std::vector<GridEdge> edges;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c + 1 < columns; ++c) edges.push_back({r * columns + c, r * columns + c + 1, true});
  for (int r = 0; r + 1 < rows; ++r)
    for (int c = 0; c < columns; ++c) edges.push_back({r * columns + c, (r + 1) * columns + c, false});
  return edges;
}

// The roadblock graph: vertices are directed roads (edge a -> b or b -> a), and a directed road
// arriving at a junction leads to every other road leaving it (the town builds connectors for
// every movement except U-turns). Strongly connected = no dead ends anywhere.
bool roadblocks_strongly_connected(int node_count, const std::vector<GridEdge>& edges) {
  std::vector<std::vector<int>> leaving(node_count);
  std::vector<int> head;
  std::vector<size_t> edge_of;
  for (size_t e = 0; e < edges.size(); ++e) {
    const GridEdge& edge = edges[e];
    if (!edge.present) continue;
    for (int dir = 0; dir < 2; ++dir) {
      if ((dir == 0 && edge.one_way < 0) || (dir == 1 && edge.one_way > 0)) continue;
      leaving[dir == 0 ? edge.a : edge.b].push_back(int(head.size()));
      head.push_back(dir == 0 ? edge.b : edge.a);
      edge_of.push_back(e);
    }
  }
  std::vector<std::vector<int>> successors(head.size());
  for (size_t v = 0; v < head.size(); ++v)
    for (int w : leaving[head[v]])
      if (edge_of[w] != edge_of[v]) successors[v].push_back(w);
  return strongly_connected(successors);
}

// Drops grid edges (making T junctions and bends) and makes roads one-way, each change kept only
// while every junction keeps two roads and the roadblock graph stays strongly connected.
void shape_topology(const TownConfig& config, int node_count, std::vector<GridEdge>& edges, Rng& rng) {
  std::vector<int> degree(node_count, 0);
  for (const GridEdge& e : edges) degree[e.a]++, degree[e.b]++;
  for (size_t i : shuffled_indices(edges.size(), rng)) {
    if (!rng.bernoulli(config.drop_road_probability)) continue;
    GridEdge& e = edges[i];
    if (degree[e.a] <= 2 || degree[e.b] <= 2) continue;
    e.present = false;
    if (roadblocks_strongly_connected(node_count, edges)) {
      degree[e.a]--, degree[e.b]--;
    } else {
      e.present = true;
    }
  }
  for (size_t i : shuffled_indices(edges.size(), rng)) {
    GridEdge& e = edges[i];
    if (!e.present || !rng.bernoulli(config.one_way_probability)) continue;
    e.one_way = rng.bernoulli(0.5) ? 1 : -1;
    if (!roadblocks_strongly_connected(node_count, edges)) e.one_way = 0;
  }
}

// Appends points every <= step from a (exclusive) to b (inclusive).
void append_segment(std::vector<Vec2>& out, Vec2 a, Vec2 b, double step) {
  int n = std::max(1, int(std::ceil(distance(a, b) / step)));
  for (int k = 1; k <= n; ++k) out.push_back(a + (b - a) * (double(k) / n));
}

struct ArcEnd {
  double radius;   // infinity for a straight piece
  Vec2 tangent;    // unit direction of travel at the end point
};

// Appends the circular arc leaving p along unit tangent t and ending at q (p exclusive). The
// sweep is twice the tangent-chord angle; points are placed relative to p (not to the centre,
// which lies very far away for nearly straight arcs).
ArcEnd append_arc(std::vector<Vec2>& out, Vec2 p, Vec2 t, Vec2 q, double step) {
  Vec2 chord = q - p;
  double half_sweep = std::atan2(cross(t, chord), dot(t, chord));
  if (std::abs(half_sweep) < 1e-9) {
    append_segment(out, p, q, step);
    return {std::numeric_limits<double>::infinity(), t};
  }
  double sweep = 2 * half_sweep;
  double r = chord.norm() / (2 * std::sin(half_sweep));  // signed: > 0 turns left
  int n = std::max(1, int(std::ceil(std::abs(r * sweep) / step)));
  for (int k = 1; k < n; ++k) {
    double angle = sweep * k / n;
    out.push_back(p + t * (r * std::sin(angle)) + t.perp() * (2 * r * std::pow(std::sin(angle / 2), 2)));
  }
  out.push_back(q);
  return {std::abs(r), t.rotated(sweep)};
}

// Two tangent-continuous arcs from (p1, t1) to (p2, t2) with equal tangent lengths (the standard
// biarc construction). Returns the smaller radius.
double append_biarc(std::vector<Vec2>& out, Vec2 p1, Vec2 t1, Vec2 p2, Vec2 t2, double step) {
  Vec2 v = p2 - p1;
  double vt = dot(v, t1 + t2);
  double denom = 2 * (1 - dot(t1, t2));
  double d = denom < 1e-12 ? dot(v, v) / (4 * dot(v, t2))
                           : (-vt + std::sqrt(vt * vt + denom * dot(v, v))) / denom;
  Vec2 joint = (p1 + p2 + (t1 - t2) * d) * 0.5;
  ArcEnd first = append_arc(out, p1, t1, joint, step);
  ArcEnd second = append_arc(out, joint, first.tangent, p2, step);
  return std::min(first.radius, second.radius);
}

// Mouth (p0, leaving along h0) to mouth (p1, arriving along h1): stub, one biarc or two around a
// sideways bulge, stub. Returns the points and the smallest radius.
std::pair<std::vector<Vec2>, double> trace_reference(Vec2 p0, double h0, Vec2 p1, double h1, double stub,
                                                     double bulge) {
  Vec2 t0 = unit(h0), t1 = unit(h1);
  Vec2 q0 = p0 + t0 * stub, q1 = p1 - t1 * stub;
  std::vector<Vec2> points{p0};
  append_segment(points, p0, q0, kReferenceStep);
  double radius;
  if (bulge == 0) {
    radius = append_biarc(points, q0, t0, q1, t1, kReferenceStep);
  } else {
    Vec2 along = (q1 - q0).normalized();
    Vec2 middle = (q0 + q1) * 0.5 + along.perp() * bulge;
    radius = append_biarc(points, q0, t0, middle, along, kReferenceStep);  // two statements: in order
    radius = std::min(radius, append_biarc(points, middle, along, q1, t1, kReferenceStep));
  }
  append_segment(points, q1, p1, kReferenceStep);
  return {std::move(points), radius};
}

}  // namespace

std::vector<size_t> shuffled_indices(size_t n, Rng& rng) {
  std::vector<size_t> order(n);
  for (size_t i = 0; i < n; ++i) order[i] = i;
  for (size_t i = n; i > 1; --i) std::swap(order[i - 1], order[size_t(rng.integer(0, int64_t(i) - 1))]);
  return order;
}

std::vector<int> strongly_connected_components(const std::vector<std::vector<int>>& successors) {
  const int n = int(successors.size());
  std::vector<int> order(n, -1), low(n, 0), component(n, -1), stack;
  std::vector<bool> on_stack(n, false);
  int visited = 0, components = 0;
  std::function<void(int)> visit = [&](int v) {
    order[v] = low[v] = visited++;
    stack.push_back(v);
    on_stack[v] = true;
    for (int w : successors[v]) {
      if (order[w] < 0) {
        visit(w);
        low[v] = std::min(low[v], low[w]);
      } else if (on_stack[w]) {
        low[v] = std::min(low[v], order[w]);
      }
    }
    if (low[v] != order[v]) return;
    int w;
    do {
      w = stack.back();
      stack.pop_back();
      on_stack[w] = false;
      component[w] = components;
    } while (w != v);
    ++components;
  };
  for (int v = 0; v < n; ++v)
    if (order[v] < 0) visit(v);
  return component;
}

bool strongly_connected(const std::vector<std::vector<int>>& successors) {
  std::vector<int> component = strongly_connected_components(successors);
  return !component.empty() && std::all_of(component.begin(), component.end(), [](int c) { return c == 0; });
}

Polyline without_short_segments(const Polyline& line, double min_gap) {
  const std::vector<Vec2>& p = line.points();
  if (p.size() < 3) return line;
  std::vector<Vec2> kept{p.front()};
  for (size_t i = 1; i + 1 < p.size(); ++i)
    if (distance(p[i], kept.back()) >= min_gap && distance(p[i], p.back()) >= min_gap) kept.push_back(p[i]);
  kept.push_back(p.back());
  return Polyline(std::move(kept));
}

double road_stub_length(const TownConfig& config) {
  // crosswalk + 0.5 m gap + 0.5 m stop line + 2 m so that the arcs start behind the stop line
  return config.crosswalk_width + 3.0;
}

std::optional<TownLayout> lay_out_town(const TownConfig& config, Rng& rng) {
  const int columns = config.grid_columns, rows = config.grid_rows;
  const int node_count = columns * rows;
  std::vector<GridEdge> edges = grid_edges(columns, rows);
  shape_topology(config, node_count, edges, rng);

  TownLayout layout;
  layout.stub_length = road_stub_length(config);
  layout.nodes.resize(node_count);
  std::vector<int> road_of_edge(edges.size(), -1);
  for (size_t e = 0; e < edges.size(); ++e) {
    const GridEdge& edge = edges[e];
    if (!edge.present) continue;
    TownRoad road;
    road.start_node = edge.one_way < 0 ? edge.b : edge.a;
    road.end_node = edge.one_way < 0 ? edge.a : edge.b;
    road.lanes_forward = int(rng.integer(config.lanes_min, config.lanes_max));
    road.lanes_backward = rng.bernoulli(config.asymmetric_lanes_probability)
                              ? int(rng.integer(config.lanes_min, config.lanes_max))
                              : road.lanes_forward;
    if (edge.one_way != 0) road.lanes_backward = 0;
    road.lane_width = rng.uniform(config.lane_width_min, config.lane_width_max);
    road.speed_limit = rng.uniform(config.speed_limit_min, config.speed_limit_max);
    road_of_edge[e] = int(layout.roads.size());
    layout.roads.push_back(std::move(road));
  }

  // Arms in the order east, north, west, south; each junction turns a little, each arm a bit more.
  std::vector<double> rotation(node_count);
  for (int n = 0; n < node_count; ++n) {
    double max_rotation = radians(config.junction_rotation_deg);
    rotation[n] = rng.uniform(-max_rotation, max_rotation);
  }
  auto add_arm = [&](int node, int road, double base_angle) {
    if (road < 0) return;
    double skew = radians(config.arm_skew_deg);
    TownNode& n = layout.nodes[node];
    n.arms.push_back({road, layout.roads[road].start_node == node,
                      base_angle + rotation[node] + rng.uniform(-skew, skew)});
    n.mouth_distance = std::max(n.mouth_distance, layout.roads[road].half_width() + config.junction_margin);
  };
  auto edge_index = [&](int node, int direction) -> int {  // 0 east, 1 north, 2 west, 3 south
    int c = node % columns, r = node / columns;
    int horizontal_count = rows * (columns - 1);
    if (direction == 0) return c + 1 < columns ? r * (columns - 1) + c : -1;
    if (direction == 2) return c > 0 ? r * (columns - 1) + c - 1 : -1;
    if (direction == 1) return r + 1 < rows ? horizontal_count + r * columns + c : -1;
    return r > 0 ? horizontal_count + (r - 1) * columns + c : -1;
  };
  for (int n = 0; n < node_count; ++n)
    for (int direction = 0; direction < 4; ++direction) {
      int e = edge_index(n, direction);
      add_arm(n, e < 0 ? -1 : road_of_edge[e], direction * kPi / 2);
    }

  // Grid lines far enough apart that every road keeps at least its drawn length between mouths.
  std::vector<double> column_x(columns, 0.0), row_y(rows, 0.0);
  for (int c = 0; c + 1 < columns; ++c) {
    double mouths = 0;
    for (int r = 0; r < rows; ++r)
      mouths = std::max(mouths, layout.nodes[r * columns + c].mouth_distance +
                                    layout.nodes[r * columns + c + 1].mouth_distance);
    column_x[c + 1] = column_x[c] + mouths + rng.uniform(config.road_length_min, config.road_length_max);
  }
  for (int r = 0; r + 1 < rows; ++r) {
    double mouths = 0;
    for (int c = 0; c < columns; ++c)
      mouths = std::max(mouths, layout.nodes[r * columns + c].mouth_distance +
                                    layout.nodes[(r + 1) * columns + c].mouth_distance);
    row_y[r + 1] = row_y[r] + mouths + rng.uniform(config.road_length_min, config.road_length_max);
  }
  for (int n = 0; n < node_count; ++n) {
    Vec2 jitter{rng.uniform(-config.node_jitter, config.node_jitter),
                rng.uniform(-config.node_jitter, config.node_jitter)};
    layout.nodes[n].center = config.origin + Vec2{column_x[n % columns], row_y[n / columns]} + jitter;
  }

  auto arm_of = [&](int node, int road) -> const TownArm& {
    for (const TownArm& arm : layout.nodes[node].arms)
      if (arm.road == road) return arm;
    fail("town layout: road {} has no arm at junction {}", road, node);
  };
  for (size_t i = 0; i < layout.roads.size(); ++i) {
    TownRoad& road = layout.roads[i];
    const TownNode& a = layout.nodes[road.start_node];
    const TownNode& b = layout.nodes[road.end_node];
    double h0 = arm_of(road.start_node, int(i)).angle;
    double h1 = arm_of(road.end_node, int(i)).angle + kPi;  // arriving at b = against b's arm
    Vec2 p0 = a.center + unit(h0) * a.mouth_distance;
    Vec2 p1 = b.center - unit(h1) * b.mouth_distance;
    double bulge = 0;
    if (rng.bernoulli(config.curved_road_probability))
      bulge = rng.uniform(-1, 1) * config.curve_bulge_max * distance(p0, p1);
    auto [points, radius] = trace_reference(p0, h0, p1, h1, layout.stub_length, bulge);
    if (radius < config.road_min_radius && bulge != 0)
      std::tie(points, radius) = trace_reference(p0, h0, p1, h1, layout.stub_length, 0);
    if (radius < config.road_min_radius) return std::nullopt;
    road.reference = without_short_segments(Polyline(std::move(points)), kMinSegment);
    road.speed_limit = std::min(road.speed_limit, std::sqrt(config.comfort_lateral_accel * radius));
  }
  return layout;
}

}  // namespace sgdrive
