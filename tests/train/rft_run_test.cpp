// Stage 3 (docs/reference/sgdrive.md §9.4) as a run: a stage-2 planner on a query cache of real scenes (random
// query states, the scenes' own metric caches for the reward) fine-tuned with DiffGRPO.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/config.h"
#include "common/error.h"
#include "model/planner/sgdrive_planner.h"
#include "query_cache_fixtures.h"
#include "scene/dataset.h"
#include "train/checkpoint.h"
#include "train/planner_run.h"
#include "train/rft_run.h"
#include "train/stage_runs.h"
#include "simworld/generate.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;
using testing::CacheDir;

// The stage-2 planner of planner_run_test: width 32 over 16-wide states.
constexpr const char* kStage2 = R"({
  "planner_preset": "tiny",
  "planner": {"width": 32, "heads": 2, "layers": 4, "cond_dim": 16, "mlp_hidden": 32, "output_dim": 32,
              "timestep_channels": 16},
  "train": {"steps": 4, "batch_size": 4, "lr": 1e-3, "warmup_steps": 1, "log_interval": 1, "seed": 3}
})";

class Stage3 : public ::testing::Test {
 protected:
  // One 12 s train log; its scenes get random query states in RUN2/cache-train.
  static void SetUpTestSuite() {
    dir_ = new CacheDir("stage3");
    const WorldPreset preset = parse_world_preset(nlohmann::json::parse(R"({
      "name": "rft-test", "seed": 5,
      "splits": {"train": {"towns": 1, "logs_per_town": 1}},
      "simulation": {"duration_s": 12},
      "sensors": {"cameras": [{"name": "cam_f0", "width": 32, "height": 18}], "lidar": {"azimuth_steps": 90}}
    })"),
                                                  "rft-test.json");
    generate_dataset(preset, path("world.sqlite"), 2);
    const std::vector<std::string> tokens = Dataset(path("world.sqlite")).scene_tokens("train");
    QueryCacheWriter writer(path("stage2/cache-train"), {false, 4});
    for (size_t i = 0; i < tokens.size(); ++i) {
      const testing::RandomScene s = testing::random_scene(200 + i);
      writer.add(tokens[i], s.states, s.status, s.history, s.future);
    }
    writer.finish();
    write_file_atomic(path("stage2.json"), kStage2);
    PlannerTrainOptions stage2;
    stage2.cache = path("stage2/cache-train");
    stage2.out = path("stage2");
    stage2.config_path = path("stage2.json");
    train_planner(stage2);
    link_world_run(path("stage2"), path("world-run"));  // the stage-1 run is never read here
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string path(const std::string& sub) { return dir_->path(sub); }

  static RftOptions options(const std::string& run, const std::string& config) {
    write_file_atomic(path(run + ".json"), config);
    RftOptions o;
    o.planner_run = path("stage2");
    o.data = path("world.sqlite");
    o.out = path(run);
    o.config_path = path(run + ".json");
    o.threads = 2;
    return o;
  }
  static CacheDir* dir_;
};
CacheDir* Stage3::dir_ = nullptr;

constexpr const char* kShort = R"({"train": {"steps": 6, "batch_size": 2, "log_interval": 1, "seed": 1},
                                  "rft": {"group_size": 4}})";

std::map<std::string, torch::Tensor> weights_of(const std::string& checkpoint) {
  const vlm::SafetensorsFile file(checkpoint + "/model.safetensors");
  std::map<std::string, torch::Tensor> out;
  for (const auto& [name, entry] : file.entries()) out[name] = file.read(name);
  return out;
}

// Every step logs the policy and behaviour-cloning terms and the rollouts' rewards; a run stopped
// after 3 steps and resumed ends bit for bit where an uninterrupted one does.
TEST_F(Stage3, TrainsOnRolloutRewardsAndResumesBitExactly) {
  const RftReport straight = train_rft(options("straight", kShort));
  EXPECT_EQ(straight.steps, 6);
  EXPECT_GT(straight.scenes, 2);
  EXPECT_GE(straight.first_reward, 0);
  EXPECT_LE(straight.first_reward, 1);
  std::ifstream log(path("straight/log.jsonl"));
  std::string line;
  int rows = 0;
  while (std::getline(log, line)) {
    const nlohmann::json row = nlohmann::json::parse(line);
    if (!row.contains("loss")) continue;
    ++rows;
    for (const char* term : {"policy", "bc", "reward", "pdms"}) EXPECT_TRUE(row.contains(term)) << line;
    EXPECT_GE(row["pdms"].get<double>(), 0);
    EXPECT_LE(row["pdms"].get<double>(), 1);
  }
  EXPECT_EQ(rows, 6);

  RftOptions first = options("resumed", kShort);
  first.stop_after = 3;
  EXPECT_EQ(train_rft(first).steps, 3);
  RftOptions rest = options("resumed", kShort);
  rest.resume = true;
  const RftReport resumed = train_rft(rest);
  EXPECT_EQ(resumed.start_step, 3);
  EXPECT_EQ(resumed.final_reward, straight.final_reward);
  const auto a = weights_of(straight.checkpoint), b = weights_of(resumed.checkpoint);
  for (const auto& [name, t] : a) EXPECT_TRUE(torch::equal(t, b.at(name))) << name;
}

// The policy starts from the stage-2 weights (a vanishing learning rate leaves them there), and
// RUN3 is an agent folder like RUN2: the same stage-1 run and the stage-2 run's planner.
TEST_F(Stage3, StartsFromTheStage2PlannerAndDrivesLikeIt) {
  const RftReport r = train_rft(options("still", R"({"train": {"steps": 1, "batch_size": 2, "lr": 1e-30},
                                                     "rft": {"group_size": 2}})"));
  const auto stage2 = weights_of(latest_checkpoint(path("stage2"))), stage3 = weights_of(r.checkpoint);
  ASSERT_EQ(stage2.size(), stage3.size());
  for (const auto& [name, t] : stage2) EXPECT_TRUE(torch::allclose(t, stage3.at(name), 0, 1e-20)) << name;
  EXPECT_EQ(world_run_of(path("still")), world_run_of(path("stage2")));
  const planner::PlannerConfig c = run_planner_config(checkpoint_config(r.checkpoint), "stage 3");
  EXPECT_EQ(c.name, "tiny");
  EXPECT_EQ(c.width, 32);
}

TEST_F(Stage3, BadConfigsAreErrors) {
  EXPECT_THROW(train_rft(options("bad1", R"({"rft": {"groupsize": 4}})")), Error);
  EXPECT_THROW(train_rft(options("bad2", R"({"rft": {"group_size": 1}})")), Error);
  EXPECT_THROW(train_rft(options("bad3", R"({"planner": {"width": 64}})")), Error);  // the planner is stage 2's
  EXPECT_THROW(train_rft(options("bad4", R"({"reward_weights": {"ego_progress": 0, "time_to_collision": 0,
                                                                 "comfort": 0}})")),
               Error);
  EXPECT_FALSE(fs::exists(path("bad3/world.json")));  // a bad config leaves no run behind
  RftOptions elsewhere = options("bad5", kShort);
  elsewhere.planner_run = path("missing");
  EXPECT_THROW(train_rft(elsewhere), Error);
}

}  // namespace
}  // namespace sgdrive
