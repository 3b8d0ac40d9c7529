// SGDrive's qualitative world figure (`sgdrive viz prediction`): per time step a
// bird's-eye view of the occupancy grid (max over height), predicted against ground truth, with
// the agents and, at t, the goal and the trajectories; the front camera beside, a legend below.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/image.h"
#include "features/agent_targets.h"
#include "features/occupancy_target.h"
#include "geometry/se2.h"
#include "scene/scene.h"

namespace sgdrive {

// One time step, everything in that frame's ego frame (docs/reference/sgdrive.md §6.1, §6.2: the t+n targets
// live in the future frame's own ego frame, the goal and trajectories in the current one).
struct WorldFigurePanel {
  std::string label;                                  // e.g. "t", "t+1 s"
  OccupancyGrid truth, predicted;                     // binary; an empty grid (0 cells) draws no cells
  std::vector<AgentTarget> agents, predicted_agents;  // boxes x, y, ., length, width, ., yaw; label 0–2
  std::optional<Vec2> goal, predicted_goal;           // §6.3
  Trajectory path, predicted_path;                    // GT future and planned poses; empty: not drawn
};

struct WorldFigure {
  std::string title;
  OccupancyGridConfig grid;              // the extent of every panel's grids
  std::vector<WorldFigurePanel> panels;  // left to right
  Image camera;                          // front camera, optional (empty: none)
  double px_per_m = 8;                   // [1, 40]; 8 gives 4 px per 0.5 m cell
};

// The figure's palette (0xRRGGBB); fills are opaque so a pixel inside a shape has its colour.
// Agent boxes take bev_color::agent of their class: ground truth outlined, predictions filled
// with predicted_agent(class); the GT path and goal are bev_color::future.
namespace world_color {
constexpr uint32_t occupied_both = 0x4d4d4d;       // predicted and true
constexpr uint32_t occupied_truth = 0xf1a7a7;      // true, missed
constexpr uint32_t occupied_predicted = 0xa6d8d4;  // predicted, false alarm
constexpr uint32_t grid_area = 0xf4f4f4;           // the grid's extent, free
constexpr uint32_t prediction = 0xd62728;          // predicted goal and path
uint32_t predicted_agent(int label);
}  // namespace world_color

// Layout: a title strip of 30·ui px, then the panels side by side, 8·ui px apart, each spanning
// the grid's y extent across and its x extent plus 6 m behind the ego upwards, ego x up and ego
// y to the left (as render_bev), ui = max(0.8, panel width / 400 px); the camera scaled to the
// panel height after the last panel; the legend below. The pixel of an ego-frame point in panel k:
Vec2 world_figure_px(const WorldFigure& figure, int panel, Vec2 ego_point);

// Grids of another shape than figure.grid, non-finite boxes, goals or poses, or px_per_m out of
// range are an Error naming the panel.
Image render_world_figure(const WorldFigure& figure);

}  // namespace sgdrive
