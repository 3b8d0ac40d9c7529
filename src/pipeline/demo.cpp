#include "pipeline/demo.h"

#include <fmt/format.h>

#include <cstdio>
#include <filesystem>

#include "common/error.h"
#include "evaluation/evaluate.h"
#include "pipeline/ablations.h"
#include "pipeline/demo_report.h"
#include "train/ego_mlp_train.h"
#include "train/rft_run.h"
#include "train/stage2_train.h"
#include "train/stage1_train.h"
#include "simworld/generate.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;

// What a demo preset runs: the world preset, the SGDrive run config (configs/sgdrive/) and
// whether the ablations of §11 follow.
struct DemoPlan {
  std::string world, sgdrive;
  bool ablations = false;
};
DemoPlan demo_plan(const std::string& preset) {
  if (preset == "tiny") return {"tiny", "tiny", false};
  if (preset == "bench") return {"tiny", "tiny-bench", true};
  fail("--preset '{}': expected tiny or bench", preset);
}

void step(int index, const std::string& what) {
  fmt::print("\n== {}/9 {}\n", index, what);
  std::fflush(stdout);  // seen at once through a pipe (tee, CI logs)
}

}  // namespace

void run_demo(const DemoRequest& request) {
  DemoPlan plan = demo_plan(request.preset);
  if (!request.config.empty()) plan.sgdrive = request.config;
  check_world_run_config(plan.sgdrive);  // before anything is written: a typo costs seconds, not stages
  const std::string& out = request.out;
  for (const char* dir : {"figures", "eval", "runs"}) fs::create_directories(out + "/" + dir);
  const std::string data = request.data.empty() ? out + "/data.sqlite" : request.data, runs = out + "/runs";

  step(1, "generate the '" + plan.world + "' synthetic data set");
  if (!request.data.empty()) require(fs::is_regular_file(data), "--data {}: no such data set", data);
  if (!fs::exists(data))
    fmt::print("{}\n", generation_line(generate_dataset(load_world_preset(plan.world), data, request.threads), data));
  else fmt::print("{} exists\n", data);

  step(2, "train the ego-status MLP baseline");
  EgoMlpTrainOptions mlp;
  mlp.data = data;
  mlp.out = runs + "/ego_mlp";
  mlp.resume = fs::exists(mlp.out + "/latest");
  mlp.threads = request.threads;
  train_ego_mlp(mlp);

  step(3, "SGDrive stage 1 (world queries, heads, trajectory text)");
  WorldTrainOptions world;
  world.data = data;
  world.out = runs + "/world";
  world.config = plan.sgdrive;
  world.resume = fs::exists(world.out + "/config.json");
  world.threads = request.threads;
  const WorldTrainReport world_report = train_world(world);
  for (const auto& [name, value] : world_report.evaluation)
    if (name.find("iou") != std::string::npos || name.find("goal_l1") != std::string::npos ||
        name.find("recall") != std::string::npos)
      fmt::print("  {:<30} {:.4f}\n", name, value);

  step(4, "SGDrive stage 2 (cache the query states, train the DiT planner)");
  SGDrivePlannerOptions planner;
  planner.world_run = world.out;
  planner.data = data;
  planner.out = runs + "/planner";
  planner.resume = true;
  planner.threads = request.threads;
  const SGDrivePlannerReport planner_report = train_sgdrive_planner(planner);
  fmt::print("planner: {} steps, final loss {:.4f}, test L1 {:.3f}\n", planner_report.planner.steps,
             planner_report.planner.final_loss, planner_report.planner.eval_l1);

  step(5, "SGDrive stage 3 (DiffGRPO: the planner rewarded by the PDM score of its rollouts)");
  RftOptions rft;
  rft.planner_run = planner.out;
  rft.data = data;
  rft.out = runs + "/rft";
  rft.resume = true;
  rft.threads = request.threads;
  const RftReport rft_report = train_rft(rft);
  fmt::print("stage 3: {} steps, rollout PDMS {:.4f} (last step)\n", rft_report.steps, rft_report.final_reward);

  step(6, "evaluate every agent on the test split (PDMS and EPDMS)");
  const std::vector<DemoAgent> agents = {{"human", "human", ""},
                                         {"constant_velocity", "constant_velocity", ""},
                                         {"ego_mlp", "ego_mlp", mlp.out},
                                         {"pdm_closed", "pdm_closed", ""},
                                         {"sgdrive_il", "sgdrive", planner.out},
                                         {"sgdrive", "sgdrive", rft.out},
                                         {"sgdrive_text", "sgdrive_text", world.out, {"per-scene", "constrained"}}};
  // One plan per scene, scored with both metrics. A text answer that holds no trajectory is a
  // result of the text planner (its valid count), not damage.
  for (const DemoAgent& a : agents)
    run_evaluate({data, "test", a.agent, a.checkpoint, a.options, {"pdms", "epdms"}, eval_path(out, a.label),
                  request.threads, {}, {}, {}, {}, a.agent == "sgdrive_text"});

  std::vector<AblationResult> ablations;
  if (plan.ablations || request.ablations) {
    step(7, "ablations (docs/reference/sgdrive.md §11)");
    ablations = run_ablations({out, data, world.out, planner.out, request.threads});
  } else {
    step(7, "ablations: skipped (--ablations or --preset bench runs them)");
  }

  step(8, "report");
  write_report(out, data, agents, world_report, ablations, request.figures);

  step(9, "summary");
  fmt::print("data set:  {}\nruns:      {}\nreport:    {}/report.md\n", data, runs, out);
}

}  // namespace sgdrive
