// Bird's-eye-view figures of scenes (docs/reference/simworld.md §6, `sgdrive viz scene`): map layers,
// route, agents with class and heading, traffic lights, ego history and future, beside the front
// camera.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/config.h"
#include "common/image.h"
#include "scene/scene.h"

namespace sgdrive {

struct BevOptions {
  double range_m = 40;   // half-width of the square view around the current ego pose
  int size_px = 640;     // square
  bool legend = true;    // the header and legend panels; off for thumbnails
};

void read_config(ConfigReader& reader, BevOptions& options);

// An extra trajectory to draw (predictions, baselines): poses in the current ego frame.
struct BevTrajectory {
  Trajectory trajectory;
  std::string label;
  uint32_t rgb = 0xd62728;
};

// The figure's palette (0xRRGGBB), public so that tests and other figures can match it. Fills are
// opaque, so a pixel inside a shape has exactly its colour.
namespace bev_color {
constexpr uint32_t background = 0xffffff;
constexpr uint32_t walkway = 0xf1ede6;
constexpr uint32_t carpark = 0xe6e6e6;
constexpr uint32_t drivable = 0xd9d9d9;
constexpr uint32_t route = 0xc6dcf0;
constexpr uint32_t ego = 0xde7061;
constexpr uint32_t history = 0x8c8c8c;
constexpr uint32_t future = 0x2e9e57;
uint32_t agent(AgentClass cls);
uint32_t traffic_light(TrafficLightState state);
}  // namespace bev_color

// Ego-centric view: the current ego rear axle at the centre, its heading pointing up (ego x up,
// ego y to the left), range_m metres from the centre to each edge. A scene without a map draws
// everything but the map layers.
Image render_bev(const Scene& scene, const BevOptions& options = {}, const std::vector<BevTrajectory>& extra = {});

// render_bev beside the scene's current front-camera image (when loaded), scaled to the BEV's
// height, under a title line.
Image render_scene_figure(const Scene& scene, const BevOptions& options = {},
                          const std::vector<BevTrajectory>& extra = {});

}  // namespace sgdrive
