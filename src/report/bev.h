// Bird's-eye-view figures of scenes (world.md §6, issue: `sgdrive viz scene`): map layers, route,
// agents with class and heading, traffic lights, ego history and future, beside the front camera.
#pragma once

#include <string>
#include <vector>

#include "common/image.h"
#include "scene/scene.h"

namespace sgdrive {

struct BevOptions {
  double range_m = 40;   // half-width of the square view around the current ego pose
  int size_px = 640;     // square
};

// An extra trajectory to draw (predictions, baselines): poses in the current ego frame.
struct BevTrajectory {
  Trajectory trajectory;
  std::string label;
  uint32_t rgb = 0xd62728;
};

// Ego-centric view: the current ego at the centre, its heading pointing up.
Image render_bev(const Scene& scene, const BevOptions& options = {}, const std::vector<BevTrajectory>& extra = {});

// render_bev beside the scene's current front-camera image (when loaded), with a title line.
Image render_scene_figure(const Scene& scene, const BevOptions& options = {},
                          const std::vector<BevTrajectory>& extra = {});

}  // namespace sgdrive
