// sgdrive export-model: a stage-1 run as a Hugging Face model directory (train/hub_export.h).
#include "cli/commands.h"
#include "train/hub_export.h"

namespace sgdrive::cli {

void add_export_model(CLI::App& app) {
  struct Request {
    std::string run, out, dtype = "bfloat16";
  };
  auto request = std::make_shared<Request>();
  CLI::App* cmd = app.add_subcommand(
      "export-model",
      "Write a stage-1 run (sgdrive train world) as a Hugging Face model directory: config.json, model.safetensors "
      "(the VLM under InternVL's names), sgdrive_simworld.safetensors (world queries, encoder, heads), tokenizer files. "
      "chat, bench vlm and train world read it with --model");
  cmd->add_option("--run", request->run, "The stage-1 run folder")->required()->check(CLI::ExistingDirectory);
  cmd->add_option("--out", request->out, "The model directory to write (must not exist)")->required();
  cmd->add_option("--dtype", request->dtype, "bfloat16 (as hubs ship InternVL3) or float32 (bit-exact)")
      ->check(CLI::IsMember({"bfloat16", "float32"}))
      ->capture_default_str();
  cmd->callback([request] { export_world_run(request->run, request->out, request->dtype); });
}

}  // namespace sgdrive::cli
