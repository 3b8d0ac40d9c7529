// sgdrive generate: synthetic towns and logs -> one dataset file (docs/reference/simworld.md).
#include <fmt/format.h>

#include "cli/commands.h"
#include "common/atomic_file.h"
#include "common/config.h"
#include "simworld/generate.h"

namespace sgdrive::cli {
namespace {

struct GenerateRequest {
  std::string preset = "tiny";
  std::string out;
  int64_t seed = -1;  // -1: the preset's seed
  int threads = 0;
};

void run_generate(const GenerateRequest& request) {
  require_distinct_outputs({{"--out", request.out}}, {{"--preset", request.preset}});
  WorldPreset preset = load_world_preset(request.preset);
  if (request.seed >= 0) preset.seed = uint64_t(request.seed);
  fmt::print("{}\n", generation_line(generate_dataset(preset, request.out, request.threads), request.out));
}

}  // namespace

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
