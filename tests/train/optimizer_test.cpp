// AdamW, gradient clipping, freezing and the data order, each against a hand computation.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "common/error.h"
#include "train/data_order.h"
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
  torch::Tensor p = torch::tensor({1.0f, -2.0f}).requires_grad_();
  torch::optim::AdamW optimizer = make_optimizer(c, {p});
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
