// The LightningDiT pieces of docs/reference/sgdrive.md §8.3.
#include <gtest/gtest.h>

#include <cmath>

#include "model/planner/dit.h"
#include "planner_fixtures.h"

namespace sgdrive::planner {
namespace {

vlm::RopeTables rope_for(const PlannerConfig& c, int64_t tokens) {
  return vlm::rope_tables(torch::arange(tokens).unsqueeze(0), c.head_dim(), c.rope_theta);
}

TEST(TimestepSinusoid, LayoutsAndFrequencies) {
  const torch::Tensor t = torch::tensor({1.0f});
  // cos first, shift 1: half 2, frequencies exp(−ln 10⁴ · i / 1) = 1, 1e-4.
  const torch::Tensor a = timestep_sinusoid(t, 4, true, 1)[0];
  const double expected_a[] = {std::cos(1.0), std::cos(1e-4), std::sin(1.0), std::sin(1e-4)};
  // sin first, shift 0: frequencies exp(−ln 10⁴ · i / 2) = 1, 1e-2.
  const torch::Tensor b = timestep_sinusoid(t, 4, false, 0)[0];
  const double expected_b[] = {std::sin(1.0), std::sin(1e-2), std::cos(1.0), std::cos(1e-2)};
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(a[i].item<double>(), expected_a[i], 1e-6) << i;
    EXPECT_NEAR(b[i].item<double>(), expected_b[i], 1e-6) << i;
  }
}

TEST(DitBlock, AdaLnZeroMakesAFreshBlockTheIdentity) {
  torch::manual_seed(3);
  const PlannerConfig c = testing::test_config();
  const torch::Tensor x = torch::randn({2, 8, c.width}), cond = torch::randn({2, c.width});
  DitBlock self_block(c, false), cross_block(c, true);
  const CrossKeysValues kv = cross_block->attention->keys_values(torch::randn({2, 11, c.width}));
  EXPECT_TRUE(torch::equal(self_block->forward(x, cond, rope_for(c, 8), nullptr), x));
  EXPECT_TRUE(torch::equal(cross_block->forward(x, cond, rope_for(c, 8), &kv), x));
  // Once the modulation is non-zero, the block is not the identity.
  torch::NoGradGuard no_grad;
  self_block->adaln[1]->as<torch::nn::Linear>()->bias.fill_(0.5);
  EXPECT_FALSE(torch::allclose(self_block->forward(x, cond, rope_for(c, 8), nullptr), x));
}

TEST(DitBlock, FreshFinalLayerIsAnUnmodulatedProjection) {
  torch::manual_seed(4);
  const PlannerConfig c = testing::test_config();
  FinalLayer final_layer(c);
  const torch::Tensor x = torch::randn({2, 8, c.width});
  const torch::Tensor expected = final_layer->linear(final_layer->norm(x));
  EXPECT_TRUE(torch::allclose(final_layer->forward(x, torch::randn({2, c.width})), expected));
}

TEST(DitAttention, QkNormMakesAttentionBlindToTheScaleOfQueriesAndKeys) {
  torch::manual_seed(5);
  const PlannerConfig c = testing::test_config();
  DitAttention attention(c);
  const torch::Tensor x = torch::randn({2, 8, c.width});
  const torch::Tensor before = attention->forward(x, rope_for(c, 8), nullptr);
  torch::NoGradGuard no_grad;
  for (auto* linear : {&attention->q, &attention->k}) {
    (*linear)->weight.mul_(7);
    (*linear)->bias.mul_(7);
  }
  EXPECT_TRUE(torch::allclose(attention->forward(x, rope_for(c, 8), nullptr), before, 1e-4, 1e-4));
  attention->v->weight.mul_(2);  // the values are not normalised
  EXPECT_FALSE(torch::allclose(attention->forward(x, rope_for(c, 8), nullptr), before, 1e-4, 1e-4));
}

TEST(DitAttention, CrossAttentionRotatesQueriesOnlySoKeyOrderDoesNotMatter) {
  torch::manual_seed(6);
  const PlannerConfig c = testing::test_config();
  DitAttention attention(c);
  const torch::Tensor x = torch::randn({1, 8, c.width}), tokens = torch::randn({1, 6, c.width});
  const CrossKeysValues kv = attention->keys_values(tokens);
  const CrossKeysValues reversed = attention->keys_values(tokens.flip(1));
  EXPECT_TRUE(torch::allclose(attention->forward(x, rope_for(c, 8), &kv),
                              attention->forward(x, rope_for(c, 8), &reversed), 1e-5, 1e-5));
  // Self-attention rotates keys too: reversing the tokens is not a mere reordering of its output.
  EXPECT_FALSE(torch::allclose(attention->forward(x.flip(1), rope_for(c, 8), nullptr).flip(1),
                               attention->forward(x, rope_for(c, 8), nullptr), 1e-4, 1e-4));
}

}  // namespace
}  // namespace sgdrive::planner
