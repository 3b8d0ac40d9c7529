// TrainConfig: strict reading, the number of steps, and the warm-up + cosine schedule against
// values worked out by hand from the formula.
#include "train/train_config.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"

namespace sgdrive {
namespace {

TrainConfig read(const std::string& text) {
  TrainConfig c;
  ConfigReader r(nlohmann::json::parse(text), "train.json");
  read_config(r, c);
  return c;
}

TEST(TrainConfig, ReadsEveryFieldAndRejectsBadOnes) {
  const TrainConfig c = read(R"({"steps": 50, "batch_size": 8, "grad_accumulation": 4, "lr": 0.002,
      "min_lr": 0.0001, "weight_decay": 0.05, "beta1": 0.8, "beta2": 0.95, "eps": 1e-6, "schedule": "cosine",
      "warmup_steps": 5, "grad_clip_norm": 1.0, "frozen": ["vision."], "seed": 7, "log_interval": 2,
      "eval_interval": 10, "checkpoint_interval": 25})");
  EXPECT_EQ(c.steps, 50);
  EXPECT_EQ(c.samples_per_step(), 32);
  EXPECT_DOUBLE_EQ(c.beta2, 0.95);
  ASSERT_EQ(c.frozen.size(), 1u);
  EXPECT_EQ(c.frozen[0], "vision.");
  EXPECT_EQ(c.seed, 7u);
  EXPECT_EQ(c.checkpoint_interval, 25);
  for (const char* bad : {R"({"stepz": 3})", R"({"batch_size": 0})", R"({"lr": -1})", R"({"schedule": "linear"})",
                          R"({"lr": 0.001, "min_lr": 0.01})", R"({"beta1": 1.0})", R"({"seed": -1})",
                          R"({"steps": 0, "epochs": 0})", R"({"frozen": "vision."})"}) {
    EXPECT_THROW(read(bad), Error) << bad;
  }
  try {
    read(R"({"warmup": 3})");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("train.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("warmup"), std::string::npos) << e.what();
  }
}

TEST(TrainConfig, StepsFromEpochsRoundUp) {
  TrainConfig c;
  c.epochs = 2;
  c.batch_size = 16;
  c.grad_accumulation = 2;
  EXPECT_EQ(c.total_steps(100), 7);  // 200 samples / 32 per update = 6.25
  c.steps = 3;
  EXPECT_EQ(c.total_steps(100), 3);
}

TEST(Schedule, WarmupThenCosineToTheFloor) {
  TrainConfig c;
  c.lr = 1e-3;
  c.min_lr = 1e-4;
  c.warmup_steps = 10;
  const int64_t total = 110;                                     // 100 decay steps
  EXPECT_DOUBLE_EQ(learning_rate(c, 0, total), 1e-4);            // 1e-3 · 1/10
  EXPECT_DOUBLE_EQ(learning_rate(c, 4, total), 5e-4);            // 1e-3 · 5/10
  EXPECT_DOUBLE_EQ(learning_rate(c, 9, total), 1e-3);
  EXPECT_DOUBLE_EQ(learning_rate(c, 10, total), 1e-3);           // cos(0) = 1
  EXPECT_NEAR(learning_rate(c, 35, total), 1e-4 + 4.5e-4 * (1 + std::sqrt(0.5)), 1e-15);  // cos(π/4)
  EXPECT_NEAR(learning_rate(c, 60, total), 5.5e-4, 1e-15);       // halfway: the mean of lr and min_lr
  EXPECT_NEAR(learning_rate(c, 110, total), 1e-4, 1e-15);        // the floor, and it stays there
  EXPECT_NEAR(learning_rate(c, 500, total), 1e-4, 1e-15);
  c.schedule = "constant";
  EXPECT_DOUBLE_EQ(learning_rate(c, 2, total), 3e-4);
  EXPECT_DOUBLE_EQ(learning_rate(c, 60, total), 1e-3);
}

}  // namespace
}  // namespace sgdrive
