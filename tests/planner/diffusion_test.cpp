// The diffusion process of docs/reference/sgdrive.md §8.4 against its formulas, evaluated by hand (Python, double
// precision) for the values quoted here.
#include <gtest/gtest.h>

#include <cmath>

#include "model/planner/diffusion.h"

namespace sgdrive::planner {
namespace {

// f(u) = cos²((u + 0.008)/1.008 · π/2); unclipped, the product telescopes to ᾱ_t = f((t+1)/T)/f(0).
double cosine_f(double u) { return std::pow(std::cos((u + 0.008) / 1.008 * M_PI / 2), 2); }

TEST(DiffusionSchedule, CosineAlphaBarMatchesTheClosedForm) {
  const DiffusionSchedule schedule(100);
  ASSERT_EQ(schedule.steps(), 100);
  EXPECT_NEAR(schedule.alpha_bar(0), 0.9993687184016583, 1e-12);
  EXPECT_NEAR(schedule.alpha_bar(20), 0.8891031287601318, 1e-12);
  EXPECT_NEAR(schedule.alpha_bar(60), 0.3261152489519777, 1e-12);
  EXPECT_NEAR(schedule.alpha_bar(80), 0.085146205654396, 1e-12);
  for (int t : {0, 7, 50, 98}) EXPECT_NEAR(schedule.alpha_bar(t), cosine_f((t + 1) / 100.0) / cosine_f(0), 1e-12) << t;
  // β_99 = 1 − f(1)/f(0.99) = 1 is clipped to 0.999, so ᾱ_99 = 0.001·ᾱ_98.
  EXPECT_NEAR(schedule.alpha_bar(99), 0.001 * schedule.alpha_bar(98), 1e-15);
  EXPECT_NEAR(schedule.alpha_bar(99), 2.4285722793500615e-07, 1e-15);
  EXPECT_EQ(schedule.alpha_bar(-1), 1.0);  // past the last step: clean
  const torch::Tensor table = schedule.alpha_bar(torch::tensor({20, 80}, torch::kLong));
  EXPECT_NEAR(table[0].item<double>(), 0.8891031287601318, 1e-7);
  EXPECT_NEAR(table[1].item<double>(), 0.085146205654396, 1e-7);
}

TEST(DiffusionSchedule, QSampleMixesSignalAndNoise) {
  const DiffusionSchedule schedule(100);
  const torch::Tensor x0 = torch::full({2, 8, 3}, 0.5), noise = torch::full({2, 8, 3}, -1.0);
  const torch::Tensor xt = q_sample(schedule, x0, torch::tensor({0, 80}, torch::kLong), noise);
  const double a0 = 0.9993687184016583, a80 = 0.085146205654396;
  EXPECT_NEAR(xt[0][3][1].item<double>(), std::sqrt(a0) * 0.5 - std::sqrt(1 - a0), 1e-6);
  EXPECT_NEAR(xt[1][7][2].item<double>(), std::sqrt(a80) * 0.5 - std::sqrt(1 - a80), 1e-6);
}

TEST(DiffusionSchedule, DdimTimestepsAreLeadingSpaced) {
  EXPECT_EQ(ddim_timesteps(100, 5), (std::vector<int64_t>{80, 60, 40, 20, 0}));
  EXPECT_EQ(ddim_timesteps(100, 1), (std::vector<int64_t>{0}));
  EXPECT_EQ(truncated_timesteps({80, 60, 40, 20, 0}, 20), (std::vector<int64_t>{20, 0}));
  EXPECT_EQ(truncated_timesteps({80, 60, 40, 20, 0}, 30), (std::vector<int64_t>{30, 20, 0}));
}

// x_80 → x_60 on three values: x̂0 unclamped (−0.313), clamped at +1, clamped at −1.
TEST(DdimStep, MatchesTheFormulasWithEtaZeroAndOne) {
  const DiffusionSchedule schedule(100);
  const torch::Tensor x = torch::tensor({0.1, 0.5, -2.0}), eps_hat = torch::tensor({0.2, 0.2, 0.1});
  const double a = schedule.alpha_bar(80), a_prev = schedule.alpha_bar(60);
  const DdimTransition deterministic = ddim_transition(x, eps_hat, a, a_prev, /*eta=*/0, /*min_std=*/1e-4);
  const DdimTransition stochastic = ddim_transition(x, eps_hat, a, a_prev, /*eta=*/1, /*min_std=*/1e-4);
  const double eta0[] = {-0.014490233403, 0.749755482396, -2.037139836601};
  const double eta1[] = {-0.106670474964, 0.649428806846, -1.214004648805};
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(deterministic.mean[i].item<double>(), eta0[i], 1e-6) << i;
    EXPECT_NEAR(stochastic.mean[i].item<double>(), eta1[i], 1e-6) << i;
  }
  EXPECT_DOUBLE_EQ(deterministic.std, 1e-4);  // σ floored at 1e-10, noise scale at min_std
  EXPECT_NEAR(stochastic.std, 0.737754795427, 1e-9);
  // Last step (ᾱ_prev = 1): σ = 0 and the mean is x̂0 itself.
  const DdimTransition last = ddim_transition(torch::tensor({0.3}), torch::tensor({0.2}), schedule.alpha_bar(0), 1,
                                              1, 1e-4);
  EXPECT_NEAR(last.mean.item<double>(), 0.2950680866549218, 1e-6);
  EXPECT_DOUBLE_EQ(last.std, 1e-4);
}

TEST(DdimSampler, AddsClippedNoiseFromTheGeneratorOnlyWhenEtaIsPositive) {
  const DiffusionSchedule schedule(100);
  const torch::Tensor start = torch::tensor({0.1, 0.5, -2.0});
  const Denoiser constant = [](const torch::Tensor& x, int64_t) { return torch::tensor({0.2, 0.2, 0.1}); };
  SamplerOptions options;
  options.eta = 1;
  options.noise_clip = 0.5;
  const DdimChain chain =
      ddim_sample(schedule, {80, 60}, start, constant, options, at::detail::createCPUGenerator(7));
  ASSERT_EQ(chain.states.size(), 3u);
  at::Generator same = at::detail::createCPUGenerator(7);
  const torch::Tensor z = torch::randn({3}, same, start.options()).clamp(-0.5, 0.5);
  const double a80 = schedule.alpha_bar(80), a60 = schedule.alpha_bar(60);
  const DdimTransition first = ddim_transition(start, constant(start, 80), a80, a60, 1, 1e-4);
  EXPECT_TRUE(torch::allclose(chain.states[1], first.mean + first.std * z, 1e-6, 1e-6));
  // The last state is clamped to [−1, 1].
  EXPECT_LE(chain.result().abs().max().item<double>(), 1.0);

  options.eta = 0;
  const DdimChain plain = ddim_sample(schedule, {80, 60}, start, constant, options, at::detail::createCPUGenerator(1));
  const DdimChain again = ddim_sample(schedule, {80, 60}, start, constant, options, at::detail::createCPUGenerator(2));
  EXPECT_TRUE(torch::allclose(plain.states[1], ddim_transition(start, constant(start, 80), a80, a60, 0, 1e-4).mean));
  EXPECT_TRUE(torch::equal(plain.result(), again.result()));  // no noise: the generator does not matter
  EXPECT_EQ(plain.timesteps, (std::vector<int64_t>{80, 60}));
}

}  // namespace
}  // namespace sgdrive::planner
