// `sgdrive viz prediction`: the qualitative figure of a stage-1 run's world heads on one
// scene, predicted against ground truth (report/world_heads_figure.h). Torch-free, for the CLI.
#pragma once

#include <string>

#include "common/image.h"

namespace sgdrive {

// The world figure of scene `token` of data set `data` under the stage-1 run in `world_run` (RUN/
// with config.json and stage1b/): panel "t" shows the occupancy grid (truth against prediction),
// the GT and detected agents, the GT and predicted goal and the GT future path; panel "t+n s" the
// dream queries' future occupancy and agents (when the run has them); the newest front camera
// beside; the title names the token and each panel's occupancy IoU. A missing run or an unknown
// token is an Error naming it.
Image render_world_prediction(const std::string& world_run, const std::string& data, const std::string& token);

}  // namespace sgdrive
