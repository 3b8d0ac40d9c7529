// sgdrive viz: pictures of scenes.
#include <fmt/format.h>

#include "cli/commands.h"
#include "common/image.h"
#include "report/bev.h"
#include "scene/dataset.h"

namespace sgdrive::cli {
namespace {

struct VizSceneRequest {
  std::string data, token, out;
  BevOptions bev;
};

void viz_scene(const VizSceneRequest& request) {
  Dataset data(request.data);
  SensorRequest sensors{{"cam_f0"}, false, {Scene::kCurrentFrame}};
  Scene scene = data.scene(request.token, sensors);
  write_png(request.out, render_scene_figure(scene, request.bev));
  fmt::print("wrote {}\n", request.out);
}

}  // namespace

void add_viz(CLI::App& app) {
  CLI::App* viz = app.add_subcommand("viz", "Render figures");
  viz->require_subcommand(1);
  auto request = std::make_shared<VizSceneRequest>();
  CLI::App* scene = viz->add_subcommand(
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

}  // namespace sgdrive::cli
