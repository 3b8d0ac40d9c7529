#include "report/bev.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "geometry/box.h"
#include "report/draw.h"
#include "scene/ego_vehicle.h"

namespace sgdrive {

namespace bev_color {

// Tableau 10 hues (distinct at a glance, as in matplotlib-based NAVSIM plots).
uint32_t agent(AgentClass cls) {
  switch (cls) {
    case AgentClass::vehicle: return 0x4e79a7;
    case AgentClass::pedestrian: return 0xf28e2b;
    case AgentClass::bicycle: return 0xb07aa1;
    case AgentClass::traffic_cone: return 0xedc948;
    case AgentClass::barrier: return 0x9c755f;
    case AgentClass::czone_sign: return 0xff9da7;
    default: return 0x76b7b2;  // generic_object
  }
}

uint32_t traffic_light(TrafficLightState state) {
  switch (state) {
    case TrafficLightState::green: return 0x2ca02c;
    case TrafficLightState::yellow: return 0xf0b400;
    case TrafficLightState::red: return 0xd62728;
    default: return 0x9e9e9e;
  }
}

}  // namespace bev_color

namespace {

// The limits `sgdrive viz` accepts: beyond 500 m agents shrink below a pixel.
constexpr double kMinRange = 5, kMaxRange = 500;
constexpr int kMinSize = 64, kMaxSize = 4096;

// Line colours over the map (the fills are in bev_color).
constexpr uint32_t kLaneOutline = 0xc8c8c8;
constexpr uint32_t kBaseline = 0xb0b0b0;
constexpr uint32_t kRoadEdge = 0x505050;
constexpr uint32_t kLaneLine = 0xffffff;
constexpr uint32_t kCenterLine = 0xe3a500;
constexpr uint32_t kStopLine = 0x6b6b6b;
constexpr uint32_t kCrosswalkStripe = 0xf7f7f7;
constexpr uint32_t kText = 0x262626;
constexpr uint32_t kArrow = 0x333333;

constexpr double kVelocityArrowS = 1.0;   // arrow = where the agent is in 1 s at its current velocity
constexpr double kMovingSpeed = 0.5;      // m/s; slower agents get no arrow (it would be a dot)
constexpr double kTrafficLightLength = 4;  // m of the connector's start painted in the light's colour
constexpr int kFuturePoses = 8;            // docs/reference/navsim.md §1: the 4 s future the scorer uses

// Size of text and lines relative to a 640 px figure, with a floor that keeps small ones legible.
double ui_scale(int size_px) { return std::max(0.8, size_px / 640.0); }

// Ego frame (x forward, y left) -> pixels, x pointing up and y to the left, rear axle at the centre.
struct View {
  SE2 ego;         // current ego pose, world frame
  double range_m;
  double centre;   // pixel coordinate of the centre on both axes
  double scale;    // pixels per metre
  double ui;       // ui_scale()

  Vec2 px(Vec2 ego_point) const { return {centre - ego_point.y * scale, centre - ego_point.x * scale}; }
  Vec2 world_px(Vec2 world) const { return px(ego.to_local(world)); }
  // Half-size of the axis-aligned world square holding the (rotated) view square.
  double world_radius() const {
    return range_m * (std::abs(std::cos(ego.heading)) + std::abs(std::sin(ego.heading)));
  }
  bool sees(const Bounds& b) const {
    double r = world_radius();
    Bounds view{ego.x - r, ego.y - r, ego.x + r, ego.y + r};
    return view.intersects(b);
  }
};

// Pixels of points in the world frame (the map) or in the current ego frame (agents, paths).
enum class Given { in_world, in_ego };
std::vector<Vec2> to_px(const View& v, const std::vector<Vec2>& points, Given frame) {
  std::vector<Vec2> out;
  out.reserve(points.size());
  for (Vec2 p : points) out.push_back(frame == Given::in_world ? v.world_px(p) : v.px(p));
  return out;
}

Bounds bounds_of_points(const std::vector<Vec2>& points) {
  Bounds b;
  for (Vec2 p : points) b.extend(p);
  return b;
}

// Polygons of one layer near the ego, in pixels.
std::vector<std::vector<Vec2>> visible_polygons(const Map& map, const View& v, MapLayer layer) {
  std::vector<std::vector<Vec2>> out;
  for (MapId id : map.proximal(v.ego.position(), v.world_radius(), layer))
    out.push_back(to_px(v, map.polygon(layer, id), Given::in_world));
  return out;
}

void fill_layer(cairo_t* cr, const View& v, const Map& map, MapLayer layer, uint32_t rgb) {
  for (const auto& polygon : visible_polygons(map, v, layer)) fill(cr, polygon, rgb);
}

// Zebra stripes run with the traffic, i.e. across the crosswalk's longest edge.
void draw_crosswalk(cairo_t* cr, const View& v, const std::vector<Vec2>& px) {
  if (px.size() < 3) return;
  fill(cr, px, bev_color::drivable);
  Vec2 along;
  for (size_t i = 0; i < px.size(); ++i) {
    Vec2 edge = px[(i + 1) % px.size()] - px[i];
    if (edge.norm() > along.norm()) along = edge;
  }
  Vec2 d = along.normalized(), n = d.perp();
  double t0 = 1e300, t1 = -1e300, s0 = 1e300, s1 = -1e300;
  for (Vec2 p : px) {
    t0 = std::min(t0, dot(p, d)), t1 = std::max(t1, dot(p, d));
    s0 = std::min(s0, dot(p, n)), s1 = std::max(s1, dot(p, n));
  }
  double period = 1.0 * v.scale, stripe = 0.5 * v.scale;  // 0.5 m paint, 0.5 m gap
  cairo_save(cr);
  trace(cr, px, true);
  cairo_clip(cr);
  for (double t = t0 + stripe / 2; t < t1; t += period)
    fill(cr, {d * t + n * s0, d * (t + stripe) + n * s0, d * (t + stripe) + n * s1, d * t + n * s1}, kCrosswalkStripe);
  cairo_restore(cr);
}

void draw_route(cairo_t* cr, const View& v, const Map& map, const Frame& frame) {
  for (MapId id : frame.roadblock_ids) {
    // NAVSIM resolves a route id as a roadblock first, then as a roadblock connector.
    const Ring* ring = nullptr;
    if (const Roadblock* rb = map.roadblock(id)) ring = &rb->polygon;
    else if (const RoadblockConnector* rc = map.roadblock_connector(id)) ring = &rc->polygon;
    if (ring && v.sees(bounds_of(*ring))) fill(cr, to_px(v, *ring, Given::in_world), bev_color::route);
  }
}

void draw_lanes(cairo_t* cr, const View& v, const Map& map) {
  double w = 0.6 * v.ui;
  for (MapId id : map.proximal(v.ego.position(), v.world_radius(), MapLayer::lane)) {
    const Lane& lane = *map.lane(id);
    trace(cr, to_px(v, lane.polygon, Given::in_world), true);
    set_color(cr, kLaneOutline);
    cairo_set_line_width(cr, w);
    cairo_stroke(cr);
    stroke(cr, to_px(v, lane.baseline.points(), Given::in_world), kBaseline, w, {2 * v.ui, 4 * v.ui});
  }
}

void draw_boundaries(cairo_t* cr, const View& v, const Map& map) {
  double w = 1.0 * v.ui;
  for (const Boundary& b : map.boundaries) {
    if (b.line.size() < 2 || !v.sees(bounds_of_points(b.line.points()))) continue;
    std::vector<Vec2> px = to_px(v, b.line.points(), Given::in_world);
    switch (b.type) {
      case BoundaryType::road_edge: stroke(cr, px, kRoadEdge, 1.6 * v.ui); break;
      case BoundaryType::lane_solid: stroke(cr, px, kLaneLine, w); break;
      case BoundaryType::lane_dashed:  // painted 3 m, gap 4 m, in metres so it scales with the view
        stroke(cr, px, kLaneLine, w, {3 * v.scale, 4 * v.scale});
        break;
      case BoundaryType::center_double:
        for (double offset : {-0.15, 0.15})
          stroke(cr, to_px(v, b.line.offset(offset).points(), Given::in_world), kCenterLine, w);
        break;
    }
  }
}

void draw_traffic_lights(cairo_t* cr, const View& v, const Map& map, const Frame& frame) {
  for (const TrafficLightStatus& light : frame.traffic_lights) {
    const LaneConnector* c = map.lane_connector(light.lane_connector_id);
    if (!c || c->baseline.size() < 2) continue;
    Polyline start = c->baseline.slice(0, std::min(kTrafficLightLength, c->baseline.length()));
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
    stroke(cr, to_px(v, start.points(), Given::in_world), bev_color::traffic_light(light.state),
           std::max(3.0 * v.ui, 0.8 * v.scale));
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);
  }
}

void draw_map(cairo_t* cr, const View& v, const Map& map, const Frame& frame) {
  fill_layer(cr, v, map, MapLayer::walkway, bev_color::walkway);
  fill_layer(cr, v, map, MapLayer::carpark_area, bev_color::carpark);
  for (MapLayer layer : {MapLayer::roadblock, MapLayer::roadblock_connector, MapLayer::intersection, MapLayer::lane,
                         MapLayer::lane_connector})
    fill_layer(cr, v, map, layer, bev_color::drivable);
  draw_route(cr, v, map, frame);
  for (const auto& polygon : visible_polygons(map, v, MapLayer::crosswalk)) draw_crosswalk(cr, v, polygon);
  draw_lanes(cr, v, map);
  draw_boundaries(cr, v, map);
  fill_layer(cr, v, map, MapLayer::stop_line, kStopLine);
  draw_traffic_lights(cr, v, map, frame);
}

void draw_arrow(cairo_t* cr, Vec2 from, Vec2 to, uint32_t rgb, double width) {
  Vec2 d = (to - from).normalized(), n = d.perp();
  double head = std::min(4.0 * width, (to - from).norm() * 0.5);
  stroke(cr, {from, to - d * head * 0.5}, rgb, width);
  fill(cr, {to, to - d * head + n * head * 0.5, to - d * head - n * head * 0.5}, rgb);
}

// Filled box with a darker outline and a tick from the centre to the front edge (the heading).
void draw_box(cairo_t* cr, const View& v, const OrientedBox& box, uint32_t rgb) {
  auto corners = box.corners();
  std::vector<Vec2> px = to_px(v, {corners.begin(), corners.end()}, Given::in_ego);
  uint32_t outline = mix_colors(rgb, 0x000000, 0.45);
  trace(cr, px, true);
  set_color(cr, rgb);
  cairo_fill_preserve(cr);
  set_color(cr, outline);
  cairo_set_line_width(cr, 1.0 * v.ui);
  cairo_stroke(cr);
  stroke(cr, {v.px(box.center.position()), v.px(box.center.apply({box.length / 2, 0}))}, outline, 1.0 * v.ui);
}

void draw_agents(cairo_t* cr, const View& v, const Frame& frame) {
  for (const Annotation& a : frame.annotations) {
    OrientedBox box{SE2(a.box.x, a.box.y, a.box.heading), a.box.length, a.box.width};
    draw_box(cr, v, box, bev_color::agent(a.cls));
    if (is_dynamic(a.cls) && a.velocity.norm() > kMovingSpeed) {
      Vec2 centre = box.center.position();
      draw_arrow(cr, v.px(centre), v.px(centre + a.velocity * kVelocityArrowS), kArrow, 1.2 * v.ui);
    }
  }
}

std::vector<Vec2> positions(const std::vector<SE2>& poses) {
  std::vector<Vec2> out;
  for (const SE2& p : poses) out.push_back(p.position());
  return out;
}

// A trajectory from the current pose (the origin) through `points` (ego frame), dots at the poses.
void draw_path(cairo_t* cr, const View& v, std::vector<Vec2> points, uint32_t rgb, double width) {
  std::vector<Vec2> px = to_px(v, points, Given::in_ego);
  px.insert(px.begin(), v.px({0, 0}));
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  stroke(cr, px, rgb, width);
  draw_dots(cr, {px.begin() + 1, px.end()}, rgb, width * 1.1);
}

void draw_ego_motion(cairo_t* cr, const View& v, const Scene& scene) {
  // History frames 0..3 end at the identity (the origin): draw from it back to the oldest.
  std::vector<Vec2> history = positions(scene.history_trajectory().poses);
  history.pop_back();
  std::reverse(history.begin(), history.end());
  draw_path(cr, v, history, bev_color::history, 2.0 * v.ui);

  std::vector<Vec2> future = positions(scene.future_trajectory(Scene::kNumFutureFrames).poses);
  // Frames beyond the scored 4 s: a thin dashed continuation from the last scored pose.
  std::vector<Vec2> tail(future.begin() + kFuturePoses - 1, future.end());
  stroke(cr, to_px(v, tail, Given::in_ego), bev_color::future, 1.2 * v.ui, {3 * v.ui, 3 * v.ui});
  future.resize(kFuturePoses);
  draw_path(cr, v, future, bev_color::future, 2.6 * v.ui);
}

void draw_extra(cairo_t* cr, const View& v, const std::vector<BevTrajectory>& extra) {
  for (const BevTrajectory& t : extra) draw_path(cr, v, positions(t.trajectory.poses), t.rgb, 2.2 * v.ui);
}

std::vector<LegendEntry> legend_entries(const Scene& scene, const std::vector<BevTrajectory>& extra) {
  std::vector<LegendEntry> entries{{"ego", bev_color::ego, Swatch::box}};
  for (int c = 0; c < kNumAgentClasses; ++c) {
    AgentClass cls = static_cast<AgentClass>(c);
    const auto& anns = scene.current().annotations;
    if (std::any_of(anns.begin(), anns.end(), [cls](const Annotation& a) { return a.cls == cls; }))
      entries.push_back({to_string(cls), bev_color::agent(cls), Swatch::box});
  }
  if (!scene.current().roadblock_ids.empty()) entries.push_back({"route", bev_color::route, Swatch::box});
  entries.push_back({"history", bev_color::history, Swatch::line});
  entries.push_back({"log future (4 s)", bev_color::future, Swatch::line});
  for (const BevTrajectory& t : extra) entries.push_back({t.label, t.rgb, Swatch::line});
  return entries;
}

void draw_header(cairo_t* cr, const View& v, const Frame& frame) {
  double pad = 7 * v.ui, font = 11 * v.ui;
  std::string title = "scene " + frame.token;
  std::string line = fmt::format("command: {}   speed: {:.1f} m/s   agents: {}", to_string(frame.command),
                                 frame.ego.velocity.norm(), frame.annotations.size());
  double w = std::max(text_width(cr, title, font * 1.1, true), text_width(cr, line, font)) + 2 * pad;
  draw_panel(cr, pad, pad, w, 2 * pad + font * 2.6);
  draw_text(cr, title, 2 * pad, 2 * pad + font * 0.9, font * 1.1, kText, true);
  draw_text(cr, line, 2 * pad, 2 * pad + font * 2.3, font, kText);
}

// 10 m where that is 8 % to 50 % of range_m (visible, not dominant); else the closest 1-2-5 length that is.
double scale_bar_m(double range_m) {
  double best = 0;
  for (double length : {1, 2, 5, 10, 20, 50, 100, 200})
    if (length >= 0.08 * range_m && length <= 0.5 * range_m &&
        (best == 0 || std::abs(std::log(length / 10)) < std::abs(std::log(best / 10))))
      best = length;
  return best;
}

// Returns the left edge of its panel, where the legend must stop.
double draw_scale_bar(cairo_t* cr, const View& v) {
  double metres = scale_bar_m(v.range_m);
  double pad = 7 * v.ui, font = 10 * v.ui, len = metres * v.scale, tick = 4 * v.ui;
  std::string label = fmt::format("{:.0f} m", metres);
  double right = 2 * v.centre - 2 * pad, base = 2 * v.centre - 2 * pad, left = right - len;
  draw_panel(cr, left - pad, base - font - tick - pad, len + 2 * pad, font + tick + 2 * pad);
  stroke(cr, {{left, base - tick}, {left, base}, {right, base}, {right, base - tick}}, kText, 1.4 * v.ui);
  draw_text(cr, label, (left + right - text_width(cr, label, font)) / 2, base - tick - 1.5 * v.ui, font, kText);
  return left - pad;
}

void check_inputs(const Scene& scene, const BevOptions& options, const std::vector<BevTrajectory>& extra) {
  require(options.size_px >= kMinSize && options.size_px <= kMaxSize, "BEV size_px = {} is out of range [{}, {}]",
          options.size_px, kMinSize, kMaxSize);
  require(options.range_m >= kMinRange && options.range_m <= kMaxRange, "BEV range_m = {} is out of range [{}, {}]",
          options.range_m, kMinRange, kMaxRange);
  require(scene.frames.size() == size_t(Scene::kNumFrames), "scene {}: {} frames, {} expected", scene.metadata.token,
          scene.frames.size(), Scene::kNumFrames);
  auto finite = [](const SE2& p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.heading); };
  for (const BevTrajectory& t : extra)
    for (size_t i = 0; i < t.trajectory.poses.size(); ++i)
      require(finite(t.trajectory.poses[i]), "trajectory '{}': pose {} is not finite", t.label, i);
  for (size_t k = 0; k < scene.frames.size(); ++k)
    require(finite(scene.frames[k].ego.pose), "scene {}: frame {} has a non-finite ego pose", scene.metadata.token, k);
  for (const Annotation& a : scene.current().annotations) {
    const Box3& b = a.box;
    require(finite(SE2(b.x, b.y, b.heading)) && std::isfinite(b.length) && std::isfinite(b.width) &&
                std::isfinite(a.velocity.x) && std::isfinite(a.velocity.y),
            "scene {}: annotation '{}' has a non-finite box or velocity", scene.metadata.token, a.track_token);
  }
}

}  // namespace

void read_config(ConfigReader& reader, BevOptions& options) {
  reader.get("range_m", options.range_m, kMinRange, kMaxRange);
  reader.get("size_px", options.size_px, kMinSize, kMaxSize);
  reader.get("legend", options.legend);
  reader.finish();
}

Image render_bev(const Scene& scene, const BevOptions& options, const std::vector<BevTrajectory>& extra) {
  check_inputs(scene, options, extra);
  const Frame& frame = scene.current();
  double half = options.size_px / 2.0;
  View v{frame.ego.pose, options.range_m, half, half / options.range_m, ui_scale(options.size_px)};
  Canvas canvas(options.size_px, options.size_px, bev_color::background);
  cairo_t* cr = canvas.cr();
  if (scene.map) draw_map(cr, v, *scene.map, frame);
  draw_agents(cr, v, frame);
  draw_box(cr, v, ego_vehicle::footprint(SE2()), bev_color::ego);
  draw_ego_motion(cr, v, scene);
  draw_extra(cr, v, extra);
  double scale_bar_left = draw_scale_bar(cr, v);
  if (options.legend) {
    draw_header(cr, v, frame);
    draw_legend(cr, legend_entries(scene, extra), 0, 2 * v.centre, scale_bar_left - 7 * v.ui, v.ui);
  }
  return canvas.to_image();
}

Image render_scene_figure(const Scene& scene, const BevOptions& options, const std::vector<BevTrajectory>& extra) {
  Image bev = render_bev(scene, options, extra);
  const CameraImage* camera = scene.current().sensors.camera("cam_f0");
  bool has_camera = camera && camera->image.width > 0 && camera->image.height > 0;
  double ui = ui_scale(options.size_px);
  int title_h = static_cast<int>(std::lround(30 * ui)), gap = has_camera ? static_cast<int>(std::lround(6 * ui)) : 0;
  double camera_scale = has_camera ? double(bev.height) / camera->image.height : 0;
  int camera_w = has_camera ? static_cast<int>(std::ceil(camera->image.width * camera_scale)) : 0;

  Canvas canvas(bev.width + gap + camera_w, title_h + bev.height, bev_color::background);
  cairo_t* cr = canvas.cr();
  paint_image(cr, bev, 0, title_h, 1);
  if (has_camera) paint_image(cr, camera->image, bev.width + gap, title_h, camera_scale);

  const SceneMetadata& m = scene.metadata;
  std::string title = fmt::format("{}   frame {}", m.log_name.empty() ? "scene" : m.log_name,
                                  m.first_frame + Scene::kCurrentFrame);
  if (!m.map_name.empty()) title += "   map " + m.map_name;
  if (!m.split.empty()) title += "   split " + m.split;
  double baseline = title_h * 0.68;
  draw_text(cr, title, 8 * ui, baseline, 14 * ui, kText, true);
  if (has_camera) draw_text(cr, "front camera (cam_f0)", bev.width + gap + 8 * ui, baseline, 13 * ui, kText);
  return canvas.to_image();
}

}  // namespace sgdrive
