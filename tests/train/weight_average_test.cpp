// The weight average of a training run (train.ema_decay) against the recurrence computed here
// from the raw weights of each step, its checkpoint file, and exact resume.
#include <gtest/gtest.h>

#include <filesystem>

#include "common/error.h"
#include "model/vlm/safetensors.h"
#include "train/checkpoint.h"
#include "train/trainer.h"
#include "train/weight_average.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;

// Fits y = 3x − 1 with a Linear(1, 1) on 8 fixed points: every step moves both weights.
struct LineFit {
  torch::nn::Linear model{nullptr};
  torch::Tensor x = torch::linspace(-1, 1, 8).unsqueeze(1), y = 3 * x - 1;
  LineFit() {
    torch::manual_seed(0);
    model = torch::nn::Linear(1, 1);
  }
  BatchLoss loss() {
    return [this](const MicroBatch& batch) {
      const torch::Tensor index = torch::tensor(batch.local(), torch::kLong);
      return LossTerms{(model(x.index_select(0, index)) - y.index_select(0, index)).pow(2).mean(), {}};
    };
  }
};

TrainConfig config(double ema_decay) {
  TrainConfig c;
  c.steps = 4;
  c.batch_size = 4;
  c.lr = 0.1;
  c.ema_decay = ema_decay;
  return c;
}

std::vector<float> weights_of(const torch::nn::Linear& m) {
  return {m->weight.item<float>(), m->bias.item<float>()};
}

std::vector<float> read_pair(const std::string& file) {
  const vlm::SafetensorsFile f(file);
  return {f.read("weight", torch::kFloat).item<float>(), f.read("bias", torch::kFloat).item<float>()};
}

TEST(WeightAverage, FollowsTheRecurrenceIsCheckpointedAndResumes) {
  const fs::path root = fs::temp_directory_path() / "sgdrive_weight_average_test";
  fs::remove_all(root);
  const double d = 0.5;
  // The raw weights after each step k = 1..4: runs without an average, stopped after k steps.
  std::vector<std::vector<float>> raw;
  {
    LineFit fit;
    raw.push_back(weights_of(fit.model));  // w0, before training
  }
  for (int k = 1; k <= 4; ++k) {
    LineFit fit;
    const std::string dir = (root / ("raw" + std::to_string(k))).string();
    train_model(config(0), *fit.model, 8, fit.loss(), TrainRun{dir, "{}", false, "raw", k});
    raw.push_back(weights_of(fit.model));
  }
  ASSERT_NE(raw[1], raw[2]);  // the weights move
  std::vector<double> expected = {raw[0][0], raw[0][1]};  // a0 = w0; a_k = d·a_{k−1} + (1 − d)·w_k
  for (int k = 1; k <= 4; ++k)
    for (int i = 0; i < 2; ++i) expected[i] = d * expected[i] + (1 - d) * raw[k][i];

  LineFit fit;
  const std::string dir = (root / "ema").string();
  const TrainSummary s = train_model(config(d), *fit.model, 8, fit.loss(), TrainRun{dir, "{}", false, "ema"});
  const std::vector<float> average = read_pair(s.checkpoint + "/" + kAverageFile);
  const std::vector<float> trained = read_pair(s.checkpoint + "/model.safetensors");
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(average[i], expected[i], 1e-6) << i;
    EXPECT_EQ(trained[i], raw[4][i]) << i;  // the average does not change the training itself
    EXPECT_EQ(weights_of(fit.model)[i], average[i]) << i;  // the model returned holds the average
  }
  // Inference weights are the average.
  LineFit loaded;
  load_model_weights(s.checkpoint, *loaded.model);
  EXPECT_EQ(weights_of(loaded.model), average);

  // Stopped after 2 steps and resumed: the same average, bit for bit.
  const std::string split_dir = (root / "split").string();
  {
    LineFit first;
    train_model(config(d), *first.model, 8, first.loss(), TrainRun{split_dir, "{}", false, "first", 2});
  }
  LineFit second;
  const TrainSummary r = train_model(config(d), *second.model, 8, second.loss(), TrainRun{split_dir, "{}", true, "second"});
  EXPECT_EQ(read_pair(r.checkpoint + "/" + kAverageFile), average);
  fs::remove_all(root);
}

TEST(WeightAverage, ADecayOutsideTheOpenUnitIntervalIsAnError) {
  LineFit fit;
  EXPECT_THROW(WeightAverage(*fit.model, 1.0), Error);
}

}  // namespace
}  // namespace sgdrive
