// sgdrive demo: the flags of pipeline/demo.h, the main job on the embedded default data.
#include "cli/commands.h"
#include "pipeline/demo.h"

namespace sgdrive::cli {

void add_demo(CLI::App& app) {
  auto request = std::make_shared<DemoRequest>();
  CLI::App* cmd = app.add_subcommand(
      "demo", "The main job on the embedded default data: generate the tiny synthetic data set, train the ego-status "
              "MLP, SGDrive stages 1, 2 and 3, evaluate human, constant velocity, ego MLP, PDM-Closed and SGDrive "
              "(PDMS, EPDMS) and write OUT/report.md. A rerun continues where a stopped one ended.");
  cmd->add_option("--out", request->out, "Output folder")->capture_default_str();
  cmd->add_option("--preset", request->preset, "tiny (about 15 min on 2 cores) or bench (longer training: the README's figures)")
      ->capture_default_str();
  cmd->add_option("--data", request->data, "Use this data set (train and test splits) instead of generating the preset's");
  cmd->add_option("--config", request->config,
                  "SGDrive run config instead of the preset's: a configs/sgdrive name or a JSON file, which may "
                  "start from a built-in one ({\"base\": \"tiny\", ...})");
  cmd->add_option("--threads", request->threads, "Worker threads (0 = all cores)")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  cmd->add_option("--figures", request->figures, "Test scenes to draw")->check(CLI::Range(0, 100))->capture_default_str();
  cmd->add_flag("--ablations", request->ablations,
                "Also run the paper's ablations (mask_mode, init_mode, condition_groups, fusion_mode; on by default "
                "with --preset bench) and add their tables to the report");
  cmd->callback([request] { run_demo(*request); });
}

}  // namespace sgdrive::cli
