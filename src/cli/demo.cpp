// sgdrive demo: the main job on the embedded default data set. For now: generate the tiny data
// set, draw a few scenes and summarise the data (later stages extend it with training,
// evaluation and the report).
#include <fmt/format.h>

#include <filesystem>

#include "cli/commands.h"
#include "common/image.h"
#include "report/bev.h"
#include "scene/dataset.h"

namespace sgdrive::cli {
namespace {

struct DemoRequest {
  std::string out = "out/demo";
  std::string preset = "tiny";
  int threads = 0;
  int figures = 3;
};

void run_demo(const DemoRequest& request) {
  std::filesystem::create_directories(request.out + "/figures");
  std::string data_path = request.out + "/data.sqlite";
  fmt::print("== 1/3 generate the '{}' synthetic data set\n", request.preset);
  run_generate({request.preset, data_path, -1, request.threads});

  fmt::print("\n== 2/3 figures\n");
  Dataset data(data_path);
  std::vector<std::string> tokens = data.scene_tokens("test");
  if (tokens.empty()) tokens = data.scene_tokens("train");
  SensorRequest sensors{{"cam_f0"}, false, {Scene::kCurrentFrame}};
  for (int i = 0; i < request.figures && !tokens.empty(); ++i) {
    const std::string& token = tokens[i * tokens.size() / request.figures];
    std::string path = fmt::format("{}/figures/scene-{}.png", request.out, token);
    write_png(path, render_scene_figure(data.scene(token, sensors)));
    fmt::print("wrote {}\n", path);
  }

  fmt::print("\n== 3/3 data set summary\n");
  print_dataset_info(data_path);
  fmt::print("\ndemo output: {}\n", request.out);
}

}  // namespace

void add_demo(CLI::App& app) {
  auto request = std::make_shared<DemoRequest>();
  CLI::App* cmd = app.add_subcommand("demo", "The main job on the embedded default data: generate the tiny "
                                             "synthetic data set, draw scenes, summarise");
  cmd->add_option("--out", request->out, "Output folder")->capture_default_str();
  cmd->add_option("--preset", request->preset, "World preset")->capture_default_str();
  cmd->add_option("--threads", request->threads, "Worker threads (0 = all cores)")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  cmd->add_option("--figures", request->figures, "Scenes to draw")->check(CLI::Range(0, 100))->capture_default_str();
  cmd->callback([request] { run_demo(*request); });
}

}  // namespace sgdrive::cli
