// sgdrive generate: synthetic towns and logs -> one dataset file (docs/reference/world.md).
#include <fmt/format.h>

#include "cli/commands.h"
#include "common/config.h"
#include "world/generate.h"

namespace sgdrive::cli {

void run_generate(const GenerateRequest& request) {
  WorldPreset preset = load_world_preset(request.preset);
  if (request.seed >= 0) preset.seed = uint64_t(request.seed);
  GenerateSummary summary = generate_dataset(preset, request.out, request.threads);
  fmt::print("wrote {} ({:.1f} MB) in {:.1f} s: {} scenes kept, {} filtered, {:.1f} scenes/s\n", request.out,
             summary.bytes / 1e6, summary.seconds, summary.total_scenes(), summary.total_filtered(),
             (summary.total_scenes() + summary.total_filtered()) / std::max(summary.seconds, 1e-9));
}

void add_generate(CLI::App& app) {
  auto request = std::make_shared<GenerateRequest>();
  CLI::App* cmd = app.add_subcommand(
      "generate", "Generate a synthetic NAVSIM-like data set (towns, logs at 2 Hz, camera, LiDAR, QA, scenes)");
  cmd->add_option("--preset", request->preset,
                  "World preset: a built-in name (" + fmt::format("{}", fmt::join(builtin_world_presets(), ", ")) +
                      ") or a JSON file")
      ->capture_default_str();
  cmd->add_option("--out", request->out, "Output data set file (SQLite); written atomically")->required();
  cmd->add_option("--seed", request->seed, "Override the preset's seed")->check(CLI::Validator(
      [](const std::string& text) { return text.rfind('-', 0) == 0 ? std::string("must be >= 0") : std::string(); },
      "SEED >= 0"));
  cmd->add_option("--threads", request->threads, "Worker threads (0 = all cores)")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  cmd->callback([request] { run_generate(*request); });
}

}  // namespace sgdrive::cli
