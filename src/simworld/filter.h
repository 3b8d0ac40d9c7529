// Trivial-scene filter, in the spirit of NAVSIM's navtrain / navtest curation (docs/reference/simworld.md §4):
// scenes where the ego stands still, or where driving on at constant velocity already matches the
// logged future, teach and test nothing.
#pragma once

#include <string>

#include "common/config.h"
#include "scene/frame.h"

namespace sgdrive {

struct SceneFilterConfig {
  bool enabled = true;
  // "stationary": the ego moves less than this over the 4 s future.
  double min_future_displacement_m = 1.0;
  // "constant_velocity": constant-velocity extrapolation of the current state ends within this
  // distance of the logged pose at 4 s, while the command says forward.
  double constant_velocity_fde_m = 1.0;
};

void read_config(ConfigReader& reader, SceneFilterConfig& config);

// Why the scene whose window starts at log frame `first_frame` is trivial, or "" to keep it.
std::string trivial_scene_reason(const Log& log, int first_frame, const SceneFilterConfig& config);

}  // namespace sgdrive
