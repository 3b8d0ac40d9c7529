#include "report/world_heads_figure.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "features/world_heads_eval.h"
#include "geometry/box.h"
#include "report/bev.h"
#include "report/draw.h"
#include "scene/ego_vehicle.h"

namespace sgdrive {

namespace world_color {

uint32_t predicted_agent(int label) { return mix_colors(bev_color::agent(agent_class_of_label(label)), 0xffffff, 0.5); }

}  // namespace world_color

namespace {

constexpr double kBehindM = 6;  // view behind the grid's x_min = 0: room for the ego's footprint
constexpr double kMinPxPerM = 1, kMaxPxPerM = 40;
constexpr double kGoalRadiusM = 1;
constexpr uint32_t kText = 0x262626;
constexpr uint32_t kGridEdge = 0xbdbdbd;
constexpr uint32_t kNeutralBox = 0x595959;  // legend swatches of "GT box" / "predicted box"

struct Layout {
  double s, ui, panel_w, panel_h, title_h, gap;
  double panel_left(int k) const { return k * (panel_w + gap); }
};

Layout layout_of(const WorldFigure& f) {
  const OccupancyGridConfig& g = f.grid;
  Layout l;
  l.s = f.px_per_m;
  l.panel_w = (g.y_max - g.y_min) * l.s;
  l.panel_h = (g.x_max - g.x_min + kBehindM) * l.s;
  l.ui = std::max(0.8, l.panel_w / 400);
  l.title_h = std::round(30 * l.ui);
  l.gap = std::round(8 * l.ui);
  return l;
}

// Pixel mapping of one panel: ego x up, ego y to the left, the grid's far corner (x_max, y_max) at
// the panel's top-left.
struct PanelView {
  Vec2 origin;  // pixel of (x_max, y_max)
  double s, ui;
  const OccupancyGridConfig& grid;
  Vec2 px(Vec2 p) const { return {origin.x + (grid.y_max - p.y) * s, origin.y + (grid.x_max - p.x) * s}; }
  std::vector<Vec2> px(const std::vector<Vec2>& points) const {
    std::vector<Vec2> out;
    for (Vec2 p : points) out.push_back(px(p));
    return out;
  }
};

bool finite(Vec2 p) { return std::isfinite(p.x) && std::isfinite(p.y); }

void check_grid(const OccupancyGrid& g, const OccupancyGridConfig& config, const std::string& what) {
  if (g.cells.empty()) return;
  require(
      g.nx == config.nx() && g.ny == config.ny() && g.nz == config.nz() && g.cells.size() == size_t(g.nx) * g.ny * g.nz,
      "world figure: {} is {}x{}x{} ({} cells), the grid config's {}x{}x{}", what, g.nx, g.ny, g.nz, g.cells.size(),
      config.nx(), config.ny(), config.nz());
}

void check_panel(const WorldFigurePanel& p, const OccupancyGridConfig& grid) {
  const std::string name = "panel '" + p.label + "'";
  check_grid(p.truth, grid, name + " truth");
  check_grid(p.predicted, grid, name + " prediction");
  for (const auto* agents : {&p.agents, &p.predicted_agents})
    for (const AgentTarget& a : *agents) {
      bool ok = std::all_of(a.box.begin(), a.box.end(), [](float v) { return std::isfinite(v); });
      require(ok && a.label >= 0 && a.label < kAgentNoObject,
              "world figure: {}: agent box '{}' is not finite or has label {} (0, 1 or 2 expected)", name,
              a.track_token, a.label);
    }
  for (const auto& goal : {p.goal, p.predicted_goal})
    require(!goal || finite(*goal), "world figure: {}: a goal is not finite", name);
  for (const auto* path : {&p.path, &p.predicted_path})
    for (const SE2& pose : path->poses)
      require(finite(pose.position()), "world figure: {}: a path pose is not finite", name);
}

void check_figure(const WorldFigure& f) {
  require(f.px_per_m >= kMinPxPerM && f.px_per_m <= kMaxPxPerM, "world figure: px_per_m = {} is out of range [{}, {}]",
          f.px_per_m, kMinPxPerM, kMaxPxPerM);
  require(!f.panels.empty(), "world figure: no panels");
  require(f.grid.nx() > 0 && f.grid.ny() > 0 && f.grid.nz() > 0, "world figure: the grid config is empty");
  for (const WorldFigurePanel& p : f.panels) check_panel(p, f.grid);
}

// Occupied anywhere in the column (ix, iy): the BEV of the grid, max over height.
bool column_occupied(const OccupancyGrid& g, int ix, int iy) {
  if (g.cells.empty()) return false;
  for (int iz = 0; iz < g.nz; ++iz)
    if (g.at(ix, iy, iz)) return true;
  return false;
}

std::vector<Vec2> rect(const PanelView& v, double x0, double x1, double y0, double y1) {
  return v.px({{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}});
}

void draw_cells(cairo_t* cr, const PanelView& v, const WorldFigurePanel& p) {
  const OccupancyGridConfig& g = v.grid;
  fill(cr, rect(v, g.x_min, g.x_max, g.y_min, g.y_max), world_color::grid_area);
  const double size = g.voxel_size;
  for (int ix = 0; ix < g.nx(); ++ix)
    for (int iy = 0; iy < g.ny(); ++iy) {
      bool truth = column_occupied(p.truth, ix, iy), predicted = column_occupied(p.predicted, ix, iy);
      if (!truth && !predicted) continue;
      uint32_t rgb = truth && predicted ? world_color::occupied_both
                     : truth            ? world_color::occupied_truth
                                        : world_color::occupied_predicted;
      double x0 = g.x_min + ix * size, y0 = g.y_min + iy * size;
      fill(cr, rect(v, x0, x0 + size, y0, y0 + size), rgb);
    }
  std::vector<Vec2> edge = rect(v, g.x_min, g.x_max, g.y_min, g.y_max);
  edge.push_back(edge.front());
  stroke(cr, edge, kGridEdge, 1);
}

OrientedBox box_of(const AgentTarget& a) { return {SE2(a.box[0], a.box[1], a.box[6]), a.box[3], a.box[4]}; }

// The outline and a tick from the centre to the front edge (the heading).
void stroke_box(cairo_t* cr, const PanelView& v, const OrientedBox& box, uint32_t rgb, double width) {
  auto corners = box.corners();
  std::vector<Vec2> outline = v.px({corners.begin(), corners.end()});
  outline.push_back(outline.front());
  stroke(cr, outline, rgb, width);
  stroke(cr, {v.px(box.center.position()), v.px(box.center.apply({box.length / 2, 0}))}, rgb, width);
}

// Predictions filled in the light class colour, ground truth outlined over them in the class colour.
void draw_agents(cairo_t* cr, const PanelView& v, const WorldFigurePanel& p) {
  for (const AgentTarget& a : p.predicted_agents) {
    OrientedBox box = box_of(a);
    auto corners = box.corners();
    fill(cr, v.px({corners.begin(), corners.end()}), world_color::predicted_agent(a.label));
    stroke_box(cr, v, box, mix_colors(world_color::predicted_agent(a.label), 0x000000, 0.3), 0.8 * v.ui);
  }
  for (const AgentTarget& a : p.agents)
    stroke_box(cr, v, box_of(a), bev_color::agent(agent_class_of_label(a.label)), 2 * v.ui);
}

// From the current pose (the origin) through the poses, dots at the poses.
void draw_path(cairo_t* cr, const PanelView& v, const Trajectory& path, uint32_t rgb) {
  if (path.poses.empty()) return;
  std::vector<Vec2> points{{0, 0}};
  for (const SE2& pose : path.poses) points.push_back(pose.position());
  std::vector<Vec2> px = v.px(points);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  stroke(cr, px, rgb, 2.2 * v.ui);
  draw_dots(cr, {px.begin() + 1, px.end()}, rgb, 2.4 * v.ui);
}

// Ground truth a ring, the prediction a diamond inside it when they agree.
void draw_goals(cairo_t* cr, const PanelView& v, const WorldFigurePanel& p) {
  const double r = kGoalRadiusM * v.s;
  if (p.goal) {
    Vec2 c = v.px(*p.goal);
    cairo_new_path(cr);
    cairo_arc(cr, c.x, c.y, r, 0, 2 * M_PI);
    set_color(cr, bev_color::future);
    cairo_set_line_width(cr, 2 * v.ui);
    cairo_stroke(cr);
  }
  if (p.predicted_goal) {
    Vec2 c = v.px(*p.predicted_goal);
    double h = 0.7 * r;
    fill(cr, {{c.x, c.y - h}, {c.x + h, c.y}, {c.x, c.y + h}, {c.x - h, c.y}}, world_color::prediction);
  }
}

void draw_panel_label(cairo_t* cr, const Layout& l, double left, const std::string& label) {
  if (label.empty()) return;
  double pad = 6 * l.ui, font = 12 * l.ui;
  draw_panel(cr, left + pad, l.title_h + pad, text_width(cr, label, font, true) + 2 * pad, font + 2 * pad);
  draw_text(cr, label, left + 2 * pad, l.title_h + 2 * pad + font * 0.85, font, kText, true);
}

void draw_world_panel(cairo_t* cr, const WorldFigure& f, const Layout& l, int k) {
  const WorldFigurePanel& p = f.panels[k];
  PanelView v{{l.panel_left(k), l.title_h}, l.s, l.ui, f.grid};
  cairo_save(cr);
  cairo_rectangle(cr, l.panel_left(k), l.title_h, l.panel_w, l.panel_h);
  cairo_clip(cr);
  draw_cells(cr, v, p);
  draw_agents(cr, v, p);
  auto ego = ego_vehicle::footprint(SE2()).corners();
  fill(cr, v.px({ego.begin(), ego.end()}), bev_color::ego);
  draw_path(cr, v, p.path, bev_color::future);
  draw_path(cr, v, p.predicted_path, world_color::prediction);
  draw_goals(cr, v, p);
  cairo_restore(cr);
  draw_panel_label(cr, l, l.panel_left(k), p.label);
}

std::vector<LegendEntry> legend_entries(const WorldFigure& f) {
  std::vector<LegendEntry> entries{{"occupied: both", world_color::occupied_both, Swatch::box},
                                   {"GT only", world_color::occupied_truth, Swatch::box},
                                   {"predicted only", world_color::occupied_predicted, Swatch::box},
                                   {"GT box", kNeutralBox, Swatch::outline},
                                   {"predicted box (light)", mix_colors(kNeutralBox, 0xffffff, 0.5), Swatch::box}};
  for (int label = 0; label < kAgentNoObject; ++label) {
    auto has = [label](const std::vector<AgentTarget>& agents) {
      return std::any_of(agents.begin(), agents.end(), [label](const AgentTarget& a) { return a.label == label; });
    };
    AgentClass cls = agent_class_of_label(label);
    if (std::any_of(f.panels.begin(), f.panels.end(),
                    [&](const WorldFigurePanel& p) { return has(p.agents) || has(p.predicted_agents); }))
      entries.push_back({to_string(cls), bev_color::agent(cls), Swatch::box});
  }
  entries.push_back({"GT future / goal (ring)", bev_color::future, Swatch::line});
  entries.push_back({"predicted path / goal (diamond)", world_color::prediction, Swatch::line});
  return entries;
}

}  // namespace

Vec2 world_figure_px(const WorldFigure& figure, int panel, Vec2 ego_point) {
  Layout l = layout_of(figure);
  return PanelView{{l.panel_left(panel), l.title_h}, l.s, l.ui, figure.grid}.px(ego_point);
}

Image render_world_figure(const WorldFigure& figure) {
  check_figure(figure);
  const Layout l = layout_of(figure);
  const int n = static_cast<int>(figure.panels.size());
  const bool has_camera = figure.camera.width > 0 && figure.camera.height > 0;
  const double camera_scale = has_camera ? l.panel_h / figure.camera.height : 0;
  const double panels_w = l.panel_left(n) - l.gap;
  const int width =
      static_cast<int>(std::ceil(panels_w + (has_camera ? l.gap + figure.camera.width * camera_scale : 0)));
  const std::vector<LegendEntry> entries = legend_entries(figure);
  const double legend_h = legend_height(Canvas(1, 1, 0xffffff).cr(), entries, 0, width, l.ui);

  Canvas canvas(width, static_cast<int>(std::ceil(l.title_h + l.panel_h + legend_h)), bev_color::background);
  cairo_t* cr = canvas.cr();
  draw_text(cr, figure.title, 8 * l.ui, l.title_h * 0.68, 14 * l.ui, kText, true);
  for (int k = 0; k < n; ++k) draw_world_panel(cr, figure, l, k);
  if (has_camera) paint_image(cr, figure.camera, panels_w + l.gap, l.title_h, camera_scale);
  draw_legend(cr, entries, 0, canvas.height(), width, l.ui);
  return canvas.to_image();
}

}  // namespace sgdrive
