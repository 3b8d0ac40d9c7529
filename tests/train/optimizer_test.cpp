// AdamW, gradient clipping, freezing and the data order, each against a hand computation.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "common/error.h"
#include "train/data_order.h"
#include "model/vlm/safetensors.h"
#include "train/trainer.h"

namespace sgdrive {
namespace {

TEST(AdamW, OneStepMatchesTheUpdateRule) {
  TrainConfig c;
  c.lr = 0.1;
  c.weight_decay = 0.01;
  c.beta1 = 0.9;
  c.beta2 = 0.999;
  c.eps = 1e-8;
  torch::nn::Module model;
  torch::Tensor p = model.register_parameter("p", torch::tensor({1.0f, -2.0f}));
  ShardedAdamW optimizer(c, model, {p});
  const double g[2] = {0.5, -0.03};
  const double p0[2] = {1.0, -2.0};
  p.mutable_grad() = torch::tensor({float(g[0]), float(g[1])});
  optimizer.step();
  for (int i = 0; i < 2; ++i) {
    // Decoupled decay, then the bias-corrected moments of step 1 (Loshchilov & Hutter, Alg. 2).
    const double m = (1 - 0.9) * g[i], v = (1 - 0.999) * g[i] * g[i];
    const double m_hat = m / (1 - 0.9), v_hat = v / (1 - 0.999);
    const double expected = p0[i] * (1 - 0.1 * 0.01) - 0.1 * m_hat / (std::sqrt(v_hat) + 1e-8);
    EXPECT_NEAR(p[i].item<double>(), expected, 1e-6) << i;
  }
  // Step 1 moves each coordinate by about lr against its gradient's sign, whatever its size.
  EXPECT_NEAR(p[0].item<double>(), 0.999 - 0.1, 1e-5);
  EXPECT_NEAR(p[1].item<double>(), -1.998 + 0.1, 1e-5);
}

// Three parameters of 100, 37 and 300 elements, laid end to end: 437.
struct ThreeParameters : torch::nn::Module {
  ThreeParameters() {
    torch::manual_seed(5);
    a = register_parameter("a", torch::randn({10, 10}));
    b = register_parameter("b", torch::randn({37}));
    c = register_parameter("c", torch::randn({3, 100}));
  }
  std::vector<torch::Tensor> all() const { return {a, b, c}; }
  torch::Tensor a, b, c;
};

TrainConfig adamw_config() {
  TrainConfig c;
  c.lr = 0.01;
  c.weight_decay = 0.1;
  return c;
}

TEST(ShardedAdamW, SharesCutTheFlatParametersAtMultiplesOf64) {
  ThreeParameters m;
  // 437 / 3 = 145.7 → 128, 2 · 437 / 3 = 291.3 → 256: shares of 128, 128 and 181 elements.
  std::vector<int64_t> sizes;
  for (int r = 0; r < 3; ++r) sizes.push_back(ShardedAdamW(adamw_config(), m, m.all(), {r, 3}).share_elements());
  EXPECT_EQ(sizes, (std::vector<int64_t>{128, 128, 181}));
  EXPECT_EQ(ShardedAdamW(adamw_config(), m, m.all()).share_elements(), 437);
  // More ranks than blocks of 64: the first ones hold nothing, the last all of the tail.
  EXPECT_EQ(ShardedAdamW(adamw_config(), m, {m.b}, {0, 2}).share_elements(), 0);
  EXPECT_EQ(ShardedAdamW(adamw_config(), m, {m.b}, {1, 2}).share_elements(), 37);
  EXPECT_THROW(ShardedAdamW(adamw_config(), m, m.all(), {3, 3}), Error);
  torch::nn::Linear other(2, 2);
  EXPECT_THROW(ShardedAdamW(adamw_config(), m, {other->weight}), Error);  // not the model's
}

// Three shares stepping the same parameters in turn (each rank's update, without the broadcast)
// give the whole optimiser's parameters bit for bit; a parameter first without a gradient is
// skipped by both, as torch's AdamW skips it.
TEST(ShardedAdamW, SharesTogetherTakeTheWholeStepBitForBit) {
  ThreeParameters whole_model, shard_model;
  ShardedAdamW whole(adamw_config(), whole_model, whole_model.all());
  std::vector<std::unique_ptr<ShardedAdamW>> shares;
  for (int r = 0; r < 3; ++r)
    shares.push_back(std::make_unique<ShardedAdamW>(adamw_config(), shard_model, shard_model.all(), ParameterShare{r, 3}));
  torch::manual_seed(9);
  for (int step = 0; step < 4; ++step) {
    whole.zero_grad();
    shares[0]->zero_grad();
    for (size_t i = 0; i < 3; ++i) {
      if (step == 0 && i == 1) continue;  // b has no gradient at the first step
      const torch::Tensor g = torch::randn(whole_model.all()[i].sizes());
      whole_model.all()[i].mutable_grad() = g.clone();
      shard_model.all()[i].mutable_grad() = g.clone();
    }
    whole.set_lr(0.01 * (step + 1));
    whole.step();
    for (auto& share : shares) {
      share->set_lr(0.01 * (step + 1));
      share->step();
    }
    for (size_t i = 0; i < 3; ++i)
      EXPECT_TRUE(torch::equal(whole_model.all()[i], shard_model.all()[i])) << "step " << step << " parameter " << i;
  }
  // b skipped one step: its update count is one less than the others'.
  const OptimizerState state = whole.gather_state(ProcessGroup::world());
  EXPECT_EQ(state.metadata.at("optimizer.a.step"), "4");
  EXPECT_EQ(state.metadata.at("optimizer.b.step"), "3");
  EXPECT_EQ(state.tensors.at("optimizer.c.exp_avg").sizes(), whole_model.c.sizes());
}

// The whole state written once resumes as shares: each reads its pieces, and the next steps are
// the whole optimiser's again.
TEST(ShardedAdamW, SharesResumeFromTheWholeState) {
  ThreeParameters whole_model, shard_model;
  ShardedAdamW whole(adamw_config(), whole_model, whole_model.all());
  torch::manual_seed(3);
  auto set_gradients = [&] {
    for (size_t i = 0; i < 3; ++i) {
      const torch::Tensor g = torch::randn(whole_model.all()[i].sizes());
      whole_model.all()[i].mutable_grad() = g.clone();
      shard_model.all()[i].mutable_grad() = g.clone();
    }
  };
  set_gradients();
  whole.step();
  const std::string path = ::testing::TempDir() + "sharded_adamw_state.safetensors";
  const OptimizerState state = whole.gather_state(ProcessGroup::world());
  vlm::write_safetensors(path, state.tensors, state.metadata);
  {
    torch::NoGradGuard no_grad;
    for (size_t i = 0; i < 3; ++i) shard_model.all()[i].copy_(whole_model.all()[i]);
  }
  std::vector<std::unique_ptr<ShardedAdamW>> shares;
  for (int r = 0; r < 2; ++r) {
    shares.push_back(std::make_unique<ShardedAdamW>(adamw_config(), shard_model, shard_model.all(), ParameterShare{r, 2}));
    shares.back()->load_state(vlm::SafetensorsFile(path));
  }
  set_gradients();
  whole.step();
  for (auto& share : shares) share->step();
  for (size_t i = 0; i < 3; ++i) EXPECT_TRUE(torch::equal(whole_model.all()[i], shard_model.all()[i])) << i;

  // A state for another model, or a garbled update count, is refused naming the file.
  ThreeParameters other;
  ShardedAdamW fewer(adamw_config(), other, {other.a});
  EXPECT_THROW(fewer.load_state(vlm::SafetensorsFile(path)), Error);
  vlm::Metadata bad = state.metadata;
  bad["optimizer.a.step"] = "1x";
  vlm::write_safetensors(path, state.tensors, bad);
  try {
    whole.load_state(vlm::SafetensorsFile(path));
    ADD_FAILURE() << "a step of '1x' was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("optimizer.a.step"), std::string::npos) << e.what();
  }
}

TEST(ClipGradients, ScalesToTheMaxNormAndReportsTheNormBefore) {
  torch::Tensor a = torch::zeros({2}, torch::requires_grad()), b = torch::zeros({1}, torch::requires_grad());
  a.mutable_grad() = torch::tensor({3.0f, 0.0f});
  b.mutable_grad() = torch::tensor({4.0f});
  EXPECT_NEAR(clip_gradients({a, b}, 0), 5.0, 1e-6);  // no clipping: only the norm
  EXPECT_FLOAT_EQ(b.grad()[0].item<float>(), 4.0f);
  EXPECT_NEAR(clip_gradients({a, b}, 1.0), 5.0, 1e-6);
  EXPECT_NEAR(a.grad()[0].item<double>(), 3.0 / 5.0, 1e-6);
  EXPECT_NEAR(b.grad()[0].item<double>(), 4.0 / 5.0, 1e-6);
  EXPECT_NEAR(clip_gradients({a, b}, 10.0), 1.0, 1e-5);  // below the bound: untouched
  EXPECT_NEAR(b.grad()[0].item<double>(), 0.8, 1e-6);
}

struct TwoLayers : torch::nn::Module {
  TwoLayers() {
    register_module("vision", vision);
    register_module("head", head);
  }
  torch::nn::Linear vision{2, 2}, head{2, 1};
};

TEST(Freezing, PrefixesFreezeTheirParametersAndTyposAreErrors) {
  TwoLayers m;
  const std::vector<torch::Tensor> trainable = apply_freezing(m, {"vision."});
  EXPECT_EQ(trainable.size(), 2u);  // head.weight, head.bias
  EXPECT_FALSE(m.vision->weight.requires_grad());
  EXPECT_TRUE(m.head->weight.requires_grad());
  EXPECT_THROW(apply_freezing(m, {"visoin."}), Error);
  EXPECT_THROW(apply_freezing(m, {"vision.", "head."}), Error);  // nothing left to train
}

TEST(DataOrder, EpochsArePermutationsAndTheStreamIsAFunctionOfSeedAndPosition) {
  DataOrder order(7, 3);
  const std::vector<int64_t> two_epochs = order.take(0, 14);
  for (int e = 0; e < 2; ++e) {
    std::set<int64_t> seen(two_epochs.begin() + 7 * e, two_epochs.begin() + 7 * (e + 1));
    EXPECT_EQ(seen.size(), 7u);
    EXPECT_EQ(*seen.begin(), 0);
    EXPECT_EQ(*seen.rbegin(), 6);
  }
  EXPECT_NE(std::vector<int64_t>(two_epochs.begin(), two_epochs.begin() + 7),
            std::vector<int64_t>(two_epochs.begin() + 7, two_epochs.end()));  // reshuffled
  DataOrder fresh(7, 3);
  const std::vector<int64_t> straddle = fresh.take(5, 4);  // last two of epoch 0, first two of epoch 1
  EXPECT_EQ(straddle, std::vector<int64_t>(two_epochs.begin() + 5, two_epochs.begin() + 9));
  EXPECT_NE(DataOrder(7, 4).take(0, 14), two_epochs);
}

}  // namespace
}  // namespace sgdrive
