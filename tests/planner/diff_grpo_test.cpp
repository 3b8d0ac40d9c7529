// DiffGRPO (docs/reference/sgdrive.md §9.4) against its formulas written out here, and the policy gradient at work
// on a reward the test defines.
#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "model/planner/diff_grpo.h"
#include "planner_fixtures.h"

namespace sgdrive::planner {
namespace {

using testing::random_inputs;
using testing::test_config;

const double kHalfLog2Pi = 0.5 * std::log(2 * M_PI);

TEST(DiffGrpo, AdvantagesAreNormalisedWithinEachScene) {
  const torch::Tensor a = group_advantages(torch::tensor({{1.0f, 2.0f, 3.0f}, {0.5f, 0.5f, 0.5f}}));
  // Row 1: mean 2, Bessel std 1. Row 2: a group without spread gives no advantage.
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(a[0][j].item<double>(), j - 1.0, 1e-6);
  for (int j = 0; j < 3; ++j) EXPECT_EQ(a[1][j].item<double>(), 0.0);
  EXPECT_THROW(group_advantages(torch::ones({4})), Error);
}

TEST(DiffGrpo, StepWeightsDiscountEarlierSteps) {
  const torch::Tensor w = step_weights(5, 0.6);
  const double expected[] = {0.1296, 0.216, 0.36, 0.6, 1.0};
  for (int k = 0; k < 5; ++k) EXPECT_NEAR(w[k].item<double>(), expected[k], 1e-7);
}

TEST(DiffGrpo, GaussianLogProbFloorsTheStdAndClampsEachElement) {
  DiffGrpoConfig c;
  const torch::Tensor mean = torch::zeros({1, 2, 3});
  // One std off: −½ − log s − ½ log 2π, with s = 0.2.
  EXPECT_NEAR(gaussian_log_prob(torch::full({1, 2, 3}, 0.2), mean, 0.2, c).item<double>(),
              -0.5 - std::log(0.2) - kHalfLog2Pi, 1e-5);
  // A rollout std of 0.04 is floored to 0.1 for the likelihood.
  EXPECT_NEAR(gaussian_log_prob(torch::full({1, 2, 3}, 0.1), mean, 0.04, c).item<double>(),
              -0.5 - std::log(0.1) - kHalfLog2Pi, 1e-5);
  // Per element: three far elements clamp at −5, three exact ones at log(1/0.01) − ½ log 2π ≈ 3.69 → 2.
  c.log_prob_min_std = 0.01;
  const torch::Tensor x = torch::tensor({0.0f, 0.0f, 0.0f, 9.0f, 9.0f, 9.0f}).view({1, 2, 3});
  EXPECT_NEAR(gaussian_log_prob(x, mean, 0.01, c).item<double>(), (3 * 2.0 + 3 * -5.0) / 6, 1e-6);
}

// Transition k's density written out from §8.4 steps 1–4 and §9.4.
torch::Tensor transition_log_prob(SGDrivePlannerImpl& p, const PlannerContext& ctx, const DdimChain& chain, size_t i) {
  const double a = p.schedule.alpha_bar(chain.timesteps[i]);
  const double ap = i + 1 < chain.timesteps.size() ? p.schedule.alpha_bar(chain.timesteps[i + 1]) : 1.0;
  const torch::Tensor& x = chain.states[i];
  const torch::Tensor eps_hat = p.forward(x, torch::full({ctx.batch()}, chain.timesteps[i], torch::kLong), ctx);
  const torch::Tensor x0 = ((x - std::sqrt(1 - a) * eps_hat) / std::sqrt(a)).clamp(-1, 1);
  const torch::Tensor eps = (x - std::sqrt(a) * x0) / std::sqrt(1 - a);
  const double sigma = std::sqrt((1 - ap) / (1 - a) * (1 - a / ap));
  const torch::Tensor mean = std::sqrt(ap) * x0 + std::sqrt(std::max(0.0, 1 - ap - sigma * sigma)) * eps;
  const double s = std::max({sigma, 0.04, 0.1});
  const torch::Tensor logp = -(chain.states[i + 1] - mean).pow(2) / (2 * s * s) - std::log(s) - kHalfLog2Pi;
  return logp.clamp(-5, 2).flatten(1).mean(1);
}

TEST(DiffGrpo, ChainLogProbsAreTheDensitiesOfTheRecordedTransitions) {
  torch::manual_seed(1);
  SGDrivePlanner planner(test_config());
  const PlannerContext ctx = planner->context(random_inputs(planner->config, 3, 2));
  const DiffGrpoConfig c;
  const DdimChain chain = planner->sample_chain(ctx, c.rollout, at::detail::createCPUGenerator(5));
  const torch::Tensor logp = chain_log_probs(*planner, ctx, chain, c);
  ASSERT_EQ(logp.sizes(), (std::vector<int64_t>{3, 5}));  // gaussian start: the 5 DDIM steps only
  for (size_t i = 0; i < 5; ++i)
    EXPECT_TRUE(torch::allclose(logp.select(1, int64_t(i)), transition_log_prob(*planner, ctx, chain, i), 1e-5, 1e-5))
        << "step " << i;
}

TEST(DiffGrpo, LearnedPriorStartIsAStepOfThePolicy) {
  PlannerConfig config = test_config();
  config.init_mode = InitMode::kLearnedPrior;
  torch::manual_seed(1);
  SGDrivePlanner planner(config);
  const PlannerContext ctx = planner->context(random_inputs(config, 2, 2));
  const DiffGrpoConfig c;
  const DdimChain chain = planner->sample_chain(ctx, c.rollout, at::detail::createCPUGenerator(5));
  const torch::Tensor logp = chain_log_probs(*planner, ctx, chain, c);
  ASSERT_EQ(logp.sizes(), (std::vector<int64_t>{2, 3}));  // the start, then t = 20 and t = 0
  const double a = planner->schedule.alpha_bar(20), s = std::sqrt(1 - a);
  const torch::Tensor start = -(chain.states[0] - std::sqrt(a) * planner->learned_prior(ctx)).pow(2) / (2 * s * s) -
                              std::log(s) - kHalfLog2Pi;
  EXPECT_TRUE(torch::allclose(logp.select(1, 0), start.clamp(-5, 2).flatten(1).mean(1), 1e-5, 1e-5));
  for (size_t i = 0; i < 2; ++i)
    EXPECT_TRUE(torch::allclose(logp.select(1, int64_t(i) + 1), transition_log_prob(*planner, ctx, chain, i), 1e-5, 1e-5));
  // The policy gradient reaches the prior.
  logp.sum().backward();
  EXPECT_GT(planner->prior_projection->weight.grad().abs().sum().item<double>(), 0);
}

TEST(DiffGrpo, LossIsTheDiscountedReinforceEstimatorPlusBehaviourCloning) {
  const DiffGrpoConfig c;  // discount 0.6, bc weight 0.1
  const DiffGrpoLoss l = diff_grpo_loss(torch::tensor({{1.0f, 2.0f}, {3.0f, 4.0f}}), torch::tensor({1.0f, -1.0f}),
                                        torch::tensor({{1.0f, 1.0f}}), c);
  // −mean(1·1·0.6, 2·1·1, 3·(−1)·0.6, 4·(−1)·1) = −(0.6 + 2 − 1.8 − 4)/4 = 0.8; L_bc = −1.
  EXPECT_NEAR(l.policy.item<double>(), 0.8, 1e-6);
  EXPECT_NEAR(l.behaviour_cloning.item<double>(), -1.0, 1e-6);
  EXPECT_NEAR(l.total.item<double>(), 0.8 - 0.1, 1e-6);
}

// The estimator climbs a reward it is given: the negative distance of the trajectory to a fixed
// target. 40 updates of 4 scenes × 8 rollouts cut the distance of the policy's samples by 40 %.
TEST(DiffGrpo, PolicyGradientRaisesAGivenReward) {
  torch::manual_seed(4);
  SGDrivePlanner planner(test_config());
  const PlannerInputs inputs = random_inputs(planner->config, 4, 7);
  DiffGrpoConfig c;
  c.bc_weight = 0;
  const torch::Tensor target = torch::full({1, 8, 3}, 0.5);
  auto distance = [&](const torch::Tensor& x) { return (x - target).abs().flatten(1).mean(1); };
  at::Generator generator = at::detail::createCPUGenerator(9);
  auto mean_distance = [&] {
    torch::NoGradGuard no_grad;
    return distance(planner->sample_chain(planner->context(inputs), c.rollout, generator).result()).mean().item<double>();
  };
  const double before = mean_distance();
  torch::optim::Adam optimizer(planner->parameters(), torch::optim::AdamOptions(1e-3));
  PlannerInputs grouped = inputs;
  for (auto& g : grouped.states.groups) g = g.repeat_interleave(c.group_size, 0);
  grouped.status = inputs.status.repeat_interleave(c.group_size, 0);
  grouped.history = inputs.history.repeat_interleave(c.group_size, 0);
  for (int step = 0; step < 40; ++step) {
    optimizer.zero_grad();
    const PlannerContext ctx = planner->context(grouped);
    const DdimChain chain = planner->sample_chain(ctx, c.rollout, generator);
    const torch::Tensor advantages = group_advantages(-distance(chain.result()).view({4, c.group_size})).flatten();
    diff_grpo_loss(chain_log_probs(*planner, ctx, chain, c), advantages, torch::zeros({1, 1}), c).total.backward();
    optimizer.step();
  }
  const double after = mean_distance();
  EXPECT_LT(after, 0.7 * before) << "before " << before << ", after " << after;
}

}  // namespace
}  // namespace sgdrive::planner
