#include "pipeline/ablations.h"

#include <fmt/format.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/config.h"
#include "common/presets.h"
#include "evaluation/evaluate.h"
#include "evaluation/results.h"
#include "train/stage2_train.h"
#include "train/stage1_train.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// One switch of §11: a merge patch on the stage-1 world model (null: the demo's stage-1 run is
// reused) and one on the stage-2 run config.
struct Ablation {
  std::string label;
  json world_model;
  json stage2;
};

// The tiny planner has 2 cross-attention layers, too few for the progressive and dedicated
// layouts (8, §11): the fusion rows compare all three on a 16-block planner, trained a third as
// long as the main one so that the three fit the bench's time.
json fusion(const std::string& mode) {
  return {{"planner", {{"layers", 16}, {"fusion_mode", mode}}}, {"train", {{"epochs", 30}}}};
}

std::vector<Ablation> ablations() {
  return {
      {"mask_mode=causal", {{"mask", {{"mode", "causal"}}}}, nullptr},
      {"init_mode=gaussian", nullptr, {{"planner", {{"init_mode", "gaussian"}}}}},
      {"condition_groups=goal", nullptr, {{"planner", {{"condition_groups", {"goal"}}}}}},
      {"condition_groups=current", nullptr, {{"planner", {{"condition_groups", {"occ", "agent", "goal"}}}}}},
      {"fusion_mode=concat (16 blocks)", nullptr, fusion("concat")},
      {"fusion_mode=progressive (16 blocks)", nullptr, fusion("progressive")},
      {"fusion_mode=dedicated (16 blocks)", nullptr, fusion("dedicated")},
  };
}

// A stage-1 run config like the demo's, its world model patched: written under `dir` as files.
std::string ablated_world_config(const std::string& world_run, const json& patch, const std::string& dir) {
  json run = read_json_file((fs::path(world_run) / "config.json").string());
  json model = load_preset_json("world_model", run.at("world_model").get<std::string>(), "world model config").json;
  model.merge_patch(patch);
  const std::string model_path = (fs::path(dir) / "world_model.json").string();
  write_file_atomic(model_path, model.dump(2) + "\n");
  run["world_model"] = model_path;
  const std::string run_path = (fs::path(dir) / "world_config.json").string();
  write_file_atomic(run_path, run.dump(2) + "\n");
  return run_path;
}

// The query states depend on the stage-1 run only: a planner ablation on the demo's stage-1 run
// reads the demo's caches (linked) instead of computing them again.
void share_query_caches(const std::string& planner_run, const std::string& out) {
  fs::create_directories(out);
  for (const auto& entry : fs::directory_iterator(planner_run)) {
    const std::string name = entry.path().filename().string();
    const fs::path link = fs::path(out) / name;
    if (entry.is_directory() && name.rfind("cache-", 0) == 0 && !fs::exists(link))
      fs::create_directory_symlink(fs::absolute(entry.path()), link);
  }
}

}  // namespace

std::vector<AblationResult> run_ablations(const AblationInputs& in) {
  std::vector<AblationResult> results;
  const std::vector<Ablation> all = ablations();
  for (size_t i = 0; i < all.size(); ++i) {
    const Ablation& a = all[i];
    fmt::print("\n-- ablation {}/{}: {}\n", i + 1, all.size(), a.label);
    std::fflush(stdout);
    const std::string dir = (fs::path(in.out) / "runs" / "ablations" / a.label).string();
    fs::create_directories(dir);
    std::string world_run = in.world_run;
    if (!a.world_model.is_null()) {
      WorldTrainOptions world;
      world.data = in.data;
      world.out = dir + "/world";
      world.config = ablated_world_config(in.world_run, a.world_model, dir);
      world.resume = fs::exists(world.out + "/config.json");
      world.threads = in.threads;
      train_world(world);
      world_run = world.out;
    }
    json stage2 = read_json_file((fs::path(in.planner_run) / "stage2.json").string());
    if (!a.stage2.is_null()) stage2.merge_patch(a.stage2);
    SGDrivePlannerOptions planner;
    planner.world_run = world_run;
    planner.data = in.data;
    planner.out = dir + "/planner";
    if (world_run == in.world_run) share_query_caches(in.planner_run, planner.out);
    planner.config_path = dir + "/stage2.json";
    write_file_atomic(planner.config_path, stage2.dump(2) + "\n");
    planner.resume = true;
    planner.threads = in.threads;
    train_sgdrive_planner(planner);
    const std::string csv = (fs::path(in.out) / "eval" / ("ablation-" + a.label + ".csv")).string();
    run_evaluate({in.data, "test", "sgdrive", planner.out, {}, {"pdms", "epdms"}, csv, in.threads, {}, {}, {}});
    results.push_back({a.label, csv});
  }
  return results;
}

}  // namespace sgdrive
