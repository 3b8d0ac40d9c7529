// sgdrive viz: pictures of scenes, and of a stage-1 run's world heads on a scene.
#include <fmt/format.h>

#include "cli/commands.h"
#include "common/atomic_file.h"
#include "common/error.h"
#include "common/image.h"
#include "report/bev.h"
#include "scene/dataset.h"
#include "train/stage1_figure.h"

namespace sgdrive::cli {
namespace {

// Checked before any work, so a long model load does not end in a refused file name.
void require_png(const std::string& out) {
  require(out.size() > 4 && out.compare(out.size() - 4, 4, ".png") == 0, "--out '{}': expected a .png file", out);
}

struct VizSceneRequest {
  std::string data, token, out;
  BevOptions bev;
};

void viz_scene(const VizSceneRequest& request) {
  require_png(request.out);
  require_distinct_outputs({{"--out", request.out}}, {{"--data", request.data}});
  Dataset data(request.data);
  SensorRequest sensors{{"cam_f0"}, false, {Scene::kCurrentFrame}};
  Scene scene = data.scene(request.token, sensors);
  write_png(request.out, render_scene_figure(scene, request.bev));
  fmt::print("wrote {}\n", request.out);
}

struct VizPredictionRequest {
  std::string checkpoint, data, token, out;
};

void viz_prediction(const VizPredictionRequest& request) {
  require_png(request.out);
  require_distinct_outputs({{"--out", request.out}}, {{"--data", request.data}});
  write_png(request.out, render_world_prediction(request.checkpoint, request.data, request.token));
  fmt::print("wrote {}\n", request.out);
}

void add_viz_scene(CLI::App& viz) {
  auto request = std::make_shared<VizSceneRequest>();
  CLI::App* scene = viz.add_subcommand(
      "scene", "Bird's-eye view of a scene (map, route, agents, lights, ego past and future) beside its front camera");
  scene->add_option("--data", request->data, "Data set file")->required();
  scene->add_option("--token", request->token, "Scene token (see `sgdrive info`)")->required();
  scene->add_option("--out", request->out, "Output PNG")->required();
  scene->add_option("--range", request->bev.range_m, "Metres from the ego to the figure's edge")
      ->check(CLI::Range(5.0, 500.0))
      ->capture_default_str();
  scene->add_option("--size", request->bev.size_px, "Bird's-eye view size in pixels")
      ->check(CLI::Range(64, 4096))
      ->capture_default_str();
  scene->callback([request] { viz_scene(*request); });
}

void add_viz_prediction(CLI::App& viz) {
  auto request = std::make_shared<VizPredictionRequest>();
  CLI::App* prediction = viz.add_subcommand(
      "prediction",
      "A stage-1 run's world heads on one scene, against ground truth (docs/reference/sgdrive.md §6), as bird's-eye views over the "
      "occupancy grid, ego forward up. Panel t: occupancy (max over height; dark = predicted and true, red = missed, "
      "teal = false alarm), GT agents outlined and detected agents filled, GT goal and GT future path against the "
      "predicted goal. Panel t+n s (with dream queries): the future frame's occupancy and agents in its own ego frame. "
      "The newest front camera beside; the title gives each panel's occupancy IoU");
  prediction->add_option("--checkpoint", request->checkpoint,
                         "Stage-1 run folder (`sgdrive train world --out RUN`: RUN/config.json, RUN/stage1b/)")
      ->required();
  prediction->add_option("--data", request->data, "Data set file")->required();
  prediction->add_option("--token", request->token, "Scene token (see `sgdrive info --list SPLIT`)")->required();
  prediction->add_option("--out", request->out, "Output PNG")->required();
  prediction->callback([request] { viz_prediction(*request); });
}

}  // namespace

void add_viz(CLI::App& app) {
  CLI::App* viz = app.add_subcommand("viz", "Render figures");
  viz->require_subcommand(1);
  add_viz_scene(*viz);
  add_viz_prediction(*viz);
}

}  // namespace sgdrive::cli
