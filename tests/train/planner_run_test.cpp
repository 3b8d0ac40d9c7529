// Stage 2 (docs/reference/sgdrive.md §9.3): the planner trained on a query cache through the generic trainer.
#include <gtest/gtest.h>

#include <filesystem>

#include "common/atomic_file.h"
#include "common/error.h"
#include "features/ego_inputs.h"
#include "model/planner/sgdrive_planner.h"
#include "query_cache_fixtures.h"
#include "train/checkpoint.h"
#include "train/planner_run.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;
using testing::CacheDir;

// A planner of width 32 over the fixtures' 16-wide states; deterministic sampling (η = 0).
constexpr const char* kConfig = R"({
  "planner_preset": "tiny",
  "planner": {"width": 32, "heads": 2, "layers": 4, "cond_dim": 16, "mlp_hidden": 32, "output_dim": 32,
              "timestep_channels": 16, "eta": 0},
  "train": {"steps": 20, "batch_size": 4, "lr": 1e-3, "warmup_steps": 2, "log_interval": 5, "seed": 3},
  "eval_batch": 3
})";

struct Stage2 : ::testing::Test {
  CacheDir dir{"stage2"};
  void SetUp() override {
    QueryCacheWriter writer(dir.path("cache"), {false, 4});
    for (int i = 0; i < 6; ++i) testing::add_scene(writer, i);
    writer.finish();
    write_file_atomic(dir.path("config.json"), kConfig);
  }
  PlannerTrainOptions options(const std::string& run) const {
    PlannerTrainOptions o;
    o.cache = dir.path("cache");
    o.eval_cache = dir.path("cache");
    o.out = dir.path(run);
    o.config_path = dir.path("config.json");
    return o;
  }
};

TEST_F(Stage2, ConfigDefaultsFollowTheRecipe) {
  const PlannerRunConfig c = parse_planner_run_config("{}", "default");
  EXPECT_EQ(c.planner.width, 384);  // small (§8.2)
  EXPECT_DOUBLE_EQ(c.train.lr, 1e-4);
  EXPECT_DOUBLE_EQ(c.train.beta2, 0.95);
  EXPECT_DOUBLE_EQ(c.train.weight_decay, 1e-4);
  EXPECT_DOUBLE_EQ(c.train.grad_clip_norm, 1.0);
  EXPECT_EQ(c.train.batch_size, 16);
  const PlannerRunConfig tiny = parse_planner_run_config(kConfig, "test");
  EXPECT_EQ(tiny.planner.name, "tiny");
  EXPECT_EQ(tiny.planner.width, 32);
  EXPECT_THROW(parse_planner_run_config(R"({"planer": {}})", "test"), Error);
  EXPECT_THROW(parse_planner_run_config(R"({"planner_preset": "huge"})", "test"), Error);
}

// Training lowers the loss, and the reported validation L1 is the L1 (metres / radians) of the
// checkpoint's sampled trajectories, recomputed here from the checkpoint itself.
TEST_F(Stage2, TrainsAndValidatesOnTheCache) {
  const PlannerTrainReport report = train_planner(options("run"));
  EXPECT_EQ(report.samples, 6);
  EXPECT_EQ(report.steps, 20);
  EXPECT_TRUE(fs::exists(dir.path("run/log.jsonl")));
  ASSERT_GE(report.eval_l1, 0);

  const PlannerRunConfig config = parse_planner_run_config(kConfig, "test");
  planner::SGDrivePlanner model(config.planner);
  load_model_weights(report.checkpoint, *model);
  model->eval();
  const QueryCache cache(dir.path("cache"));
  at::Generator generator = at::detail::createCPUGenerator(3);  // train.seed, shared by the eval batches of 3
  double sum = 0;
  for (const std::vector<int64_t>& samples : {std::vector<int64_t>{0, 1, 2}, std::vector<int64_t>{3, 4, 5}}) {
    const CachedBatch batch = cache.batch(samples);
    const torch::Tensor predicted = model->sample(batch.inputs, generator);
    for (int i = 0; i < 3; ++i) {
      auto values = [&](const torch::Tensor& t) {
        const torch::Tensor row = t[i].contiguous();
        return std::vector<float>(row.data_ptr<float>(), row.data_ptr<float>() + row.numel());
      };
      const Trajectory p = denormalize_trajectory(values(predicted)), g = denormalize_trajectory(values(batch.future));
      for (int k = 0; k < 8; ++k)
        sum += std::abs(p.poses[k].x - g.poses[k].x) + std::abs(p.poses[k].y - g.poses[k].y) +
               std::abs(p.poses[k].heading - g.poses[k].heading);
    }
  }
  EXPECT_NEAR(report.eval_l1, sum / (6 * 8 * 3), 1e-5);
}

// A run stopped after 8 steps and resumed ends bit for bit where an uninterrupted one does.
TEST_F(Stage2, ResumesBitExactly) {
  const PlannerTrainReport straight = train_planner(options("straight"));
  PlannerTrainOptions first = options("resumed");
  first.stop_after = 8;
  EXPECT_EQ(train_planner(first).steps, 8);
  PlannerTrainOptions rest = options("resumed");
  rest.resume = true;
  const PlannerTrainReport resumed = train_planner(rest);
  EXPECT_EQ(resumed.start_step, 8);
  EXPECT_EQ(resumed.final_loss, straight.final_loss);
  const vlm::SafetensorsFile a(straight.checkpoint + "/model.safetensors"), b(resumed.checkpoint + "/model.safetensors");
  for (const auto& [name, entry] : a.entries()) EXPECT_TRUE(torch::equal(a.read(name), b.read(name))) << name;
}

TEST_F(Stage2, ACacheThatDoesNotFitThePlannerIsAnError) {
  write_file_atomic(dir.path("wide.json"), R"({"planner_preset": "tiny", "train": {"steps": 1}})");
  PlannerTrainOptions o = options("wide");
  o.config_path = dir.path("wide.json");
  try {
    train_planner(o);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("query states are 16 wide, planner.cond_dim is 256"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace sgdrive
