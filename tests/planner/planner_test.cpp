// The planner of docs/reference/sgdrive.md §8: its presets, shapes, conditioning switches (§11), K/V reuse, the
// learned prior and a short over-fitting run.
#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "model/planner/sgdrive_planner.h"
#include "planner_fixtures.h"

namespace sgdrive::planner {
namespace {

using world_model::FusionMode;
using world_model::QueryGroup;

PlannerConfig parse(const std::string& text) {
  ConfigReader reader(nlohmann::json::parse(text), "test.json");
  PlannerConfig c;
  read_config(reader, c);
  return c;
}

int64_t parameter_count(torch::nn::Module& m) {
  int64_t n = 0;
  for (const auto& p : m.parameters()) n += p.numel();
  return n;
}

TEST(PlannerConfig, PresetsAndValidation) {
  const PlannerConfig small = load_planner_config("small");
  EXPECT_EQ(small.width, 384);
  EXPECT_EQ(small.layers, 16);
  EXPECT_EQ(small.cond_dim, 1536);
  EXPECT_EQ(small.condition_groups.size(), 5u);
  EXPECT_EQ(load_planner_config("large").width, 1536);
  EXPECT_EQ(load_planner_config("tiny").cond_dim, 256);

  const PlannerConfig c = parse(R"({"condition_groups": ["goal", "occ"], "init_mode": "learned_prior"})");
  EXPECT_EQ(c.condition_groups, (std::vector<QueryGroup>{QueryGroup::kOcc, QueryGroup::kGoal}));  // group order
  EXPECT_EQ(c.init_mode, InitMode::kLearnedPrior);
  auto fails_with = [](const std::string& text, const std::string& part) {
    try {
      parse(text);
      ADD_FAILURE() << "no error for " << text;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  fails_with(R"({"widht": 3})", "unknown field 'widht'");
  fails_with(R"({"condition_groups": ["lane"]})", "'lane'");
  fails_with(R"({"init_mode": "anchors"})", "init_mode");
  fails_with(R"({"layers": 4, "fusion_mode": "progressive"})", "8 cross-attention layers");
  fails_with(R"({"fusion_mode": "dedicated", "condition_groups": ["occ"]})", "layer 2 sees none");
  fails_with(R"({"heads": 5})", "multiple of heads");
  fails_with(R"({"t_trunc": 100})", "t_trunc");
}

TEST(PlannerConfig, CrossKeyGroupsFollowFusionModeAndConditionGroups) {
  PlannerConfig c;
  c.condition_groups = {QueryGroup::kOcc, QueryGroup::kAgent, QueryGroup::kGoal};
  c.fusion_mode = FusionMode::kProgressive;
  const auto groups = c.cross_key_groups();
  ASSERT_EQ(groups.size(), 8u);
  EXPECT_EQ(groups[0], (std::vector<QueryGroup>{QueryGroup::kOcc}));
  EXPECT_EQ(groups[3], (std::vector<QueryGroup>{QueryGroup::kOcc, QueryGroup::kAgent}));
  EXPECT_EQ(groups[7], (std::vector<QueryGroup>{QueryGroup::kOcc, QueryGroup::kAgent, QueryGroup::kGoal}));
}

// §8.2 module by module: lin(i, o) = i·o + o, LayerNorm 2n, RMSNorm n.
TEST(SGDrivePlanner, SmallPresetHasTheParameterCountOfItsModules) {
  const PlannerConfig c = load_planner_config("small");
  auto lin = [](int64_t i, int64_t o) { return i * o + o; };
  const int64_t W = 384, d = 1536, H = 1024, O = 512;
  const int64_t history = lin(12, H) + 2 * H + lin(H, W), ego = lin(8, H) + 2 * H + lin(H, W);
  const int64_t encoders = lin(d, W) + history + ego;
  const int64_t action = lin(3, W) + lin(2 * W, W) + lin(W, W) + 8 * W + lin(3 * W, W);
  const int64_t time = lin(256, W) + lin(W, W);
  const int64_t block = 2 * W + 4 * lin(W, W) + 2 * (W / 8) + lin(W, 2 * W) + lin(W, W) + lin(W, 6 * W);
  const int64_t head = W + lin(W, 2 * W) + lin(W, O) + lin(O, H) + 2 * H + lin(H, 3);
  SGDrivePlanner planner(c);
  EXPECT_EQ(parameter_count(*planner), encoders + action + time + 16 * block + head);
  EXPECT_EQ(parameter_count(*planner), 34329219);  // ≈ 34 M (§8.2)
}

TEST(SGDrivePlanner, ShapesAndBadInputs) {
  const PlannerConfig c = testing::test_config();
  SGDrivePlanner planner(c);
  PlannerInputs in = testing::random_inputs(c, 3, 1);
  const PlannerContext ctx = planner->context(in);
  EXPECT_EQ(ctx.cross.size(), 2u);
  const torch::Tensor eps = planner->forward(torch::randn({3, 8, 3}), torch::tensor({0, 50, 99}), ctx);
  EXPECT_EQ(eps.sizes(), (std::vector<int64_t>{3, 8, 3}));
  const torch::Tensor trajectory = planner->sample(in, at::detail::createCPUGenerator(1));
  EXPECT_EQ(trajectory.sizes(), (std::vector<int64_t>{3, 8, 3}));
  EXPECT_LE(trajectory.abs().max().item<double>(), 1.0);

  PlannerInputs missing = in;
  missing.states.groups[int(QueryGroup::kGoal)] = torch::Tensor();
  EXPECT_THROW(planner->context(missing), Error);
  PlannerInputs wide = in;
  wide.states.groups[0] = torch::randn({3, 5, c.cond_dim + 1});
  EXPECT_THROW(planner->context(wide), Error);
  PlannerInputs short_history = in;
  short_history.history = torch::randn({3, 11});
  EXPECT_THROW(planner->context(short_history), Error);
  EXPECT_THROW(planner->forward(torch::randn({3, 7, 3}), torch::tensor({0, 1, 2}), ctx), Error);
}

// The context (E, K/V of every cross layer) is computed once per sampling call: sampling with it
// gives exactly what a sampler that recomputes everything at every step gives.
TEST(SGDrivePlanner, SamplingReusesTheContextAcrossSteps) {
  const PlannerConfig c = testing::test_config();
  SGDrivePlanner planner(c);
  torch::NoGradGuard no_grad;
  for (auto& p : planner->parameters()) p.add_(torch::randn_like(p) * 0.05);  // non-trivial adaLN
  const PlannerInputs in = testing::random_inputs(c, 2, 2);
  const torch::Tensor reused = planner->sample(in, at::detail::createCPUGenerator(11));

  at::Generator generator = at::detail::createCPUGenerator(11);
  const torch::Tensor start = torch::randn({2, c.poses, 3}, generator, torch::kFloat);
  int contexts = 0;
  const Denoiser recompute = [&](const torch::Tensor& x, int64_t t) {
    ++contexts;
    return planner->forward(x, torch::full({2}, t, torch::kLong), planner->context(in));
  };
  SamplerOptions options;
  options.eta = c.eta;
  const DdimChain fresh = ddim_sample(planner->schedule, ddim_timesteps(100, 5), start, recompute, options, generator);
  EXPECT_EQ(contexts, 5);
  EXPECT_TRUE(torch::equal(reused, fresh.result()));
}

// §11: perturbing a group no layer / config sees leaves the output unchanged; one it sees changes it.
TEST(SGDrivePlanner, ConditionGroupsDecideWhichTokensEnterE) {
  PlannerConfig c = testing::test_config();
  c.condition_groups = {QueryGroup::kOcc, QueryGroup::kAgent};
  SGDrivePlanner planner(c);
  torch::NoGradGuard no_grad;
  for (auto& p : planner->parameters()) p.add_(torch::randn_like(p) * 0.05);
  const PlannerInputs in = testing::random_inputs(c, 2, 3);
  const torch::Tensor x = torch::randn({2, 8, 3}), t = torch::tensor({30, 70});
  const torch::Tensor base = planner->forward(x, t, planner->context(in));
  for (QueryGroup g : world_model::kAllQueryGroups) {
    PlannerInputs changed = in;
    changed.states.groups[int(g)] = in.states[g] + 1;
    const bool seen = g == QueryGroup::kOcc || g == QueryGroup::kAgent;
    EXPECT_EQ(torch::equal(planner->forward(x, t, planner->context(changed)), base), !seen)
        << world_model::query_group_name(g);
  }
  PlannerInputs without_future = in;
  without_future.states.groups[int(QueryGroup::kOccFuture)] = torch::Tensor();  // never read
  EXPECT_TRUE(torch::equal(planner->forward(x, t, planner->context(without_future)), base));
}

// Each cross-attention layer's K/V come from its fusion_mode key groups only (§11 (a), (b)).
TEST(SGDrivePlanner, FusionModesDecideWhichTokensEachCrossLayerSees) {
  for (FusionMode mode : {FusionMode::kConcat, FusionMode::kProgressive, FusionMode::kDedicated}) {
    PlannerConfig c = testing::test_config(16);
    c.fusion_mode = mode;
    SGDrivePlanner planner(c);
    torch::NoGradGuard no_grad;
    const PlannerInputs in = testing::random_inputs(c, 1, 4);
    const PlannerContext base = planner->context(in);
    const auto key_groups = world_model::fusion_key_groups(mode, 8);
    for (QueryGroup g : world_model::kAllQueryGroups) {
      PlannerInputs changed = in;
      changed.states.groups[int(g)] = in.states[g] + 1;
      const PlannerContext other = planner->context(changed);
      for (int layer = 0; layer < 8; ++layer) {
        const auto& groups = key_groups[layer];
        const bool seen = std::find(groups.begin(), groups.end(), g) != groups.end();
        EXPECT_EQ(torch::equal(other.cross[layer].keys, base.cross[layer].keys), !seen)
            << "mode " << int(mode) << " layer " << layer << " group " << world_model::query_group_name(g);
        EXPECT_EQ(torch::equal(other.cross[layer].values, base.cross[layer].values), !seen);
      }
    }
    // The number of key tokens is the sum of the layer's groups' tokens (5, 3, 1, 5, 3).
    const int64_t tokens[] = {5, 3, 1, 5, 3};
    for (int layer = 0; layer < 8; ++layer) {
      int64_t expected = 0;
      for (QueryGroup g : key_groups[layer]) expected += tokens[int(g)];
      EXPECT_EQ(base.cross[layer].keys.size(2), expected);
    }
  }
}

// learned_prior: the chain starts at t_trunc from √ᾱ·prior + √(1−ᾱ)·z and runs the steps below it.
TEST(SGDrivePlanner, LearnedPriorStartsFromTheNoisedPrior) {
  PlannerConfig c = testing::test_config();
  c.init_mode = InitMode::kLearnedPrior;
  c.t_trunc = 20;
  SGDrivePlanner planner(c);
  const PlannerInputs in = testing::random_inputs(c, 2, 5);
  const PlannerContext ctx = planner->context(in);
  const DdimChain chain = planner->sample_chain(ctx, SamplerOptions{}, at::detail::createCPUGenerator(9));
  EXPECT_EQ(chain.timesteps, (std::vector<int64_t>{20, 0}));
  ASSERT_EQ(chain.states.size(), 3u);
  at::Generator generator = at::detail::createCPUGenerator(9);
  const torch::Tensor z = torch::randn({2, c.poses, 3}, generator, torch::kFloat);
  const double a = 0.8891031287601318;  // ᾱ_20
  torch::NoGradGuard no_grad;
  const torch::Tensor expected = std::sqrt(a) * planner->learned_prior(ctx) + std::sqrt(1 - a) * z;
  EXPECT_TRUE(torch::allclose(chain.states[0], expected, 1e-5, 1e-5));
  // The loss adds the prior's L1 to the GT.
  const torch::Tensor future = torch::zeros({2, c.poses, 3});
  const PlannerLoss loss = planner->loss(in, future);
  ASSERT_TRUE(loss.prior.defined());
  EXPECT_NEAR(loss.prior.item<double>(), planner->learned_prior(ctx).abs().mean().item<double>(), 1e-6);
  EXPECT_NEAR(loss.total.item<double>(), loss.epsilon.item<double>() + loss.prior.item<double>(), 1e-6);
  // A Gaussian planner has no prior.
  SGDrivePlanner gaussian(testing::test_config());
  EXPECT_FALSE(gaussian->loss(in, future).prior.defined());
  EXPECT_THROW(gaussian->learned_prior(gaussian->context(in)), Error);
}

// A tiny planner (one self- and one cross-attention block) memorises four trajectories: the ε loss
// falls by a large factor and DDIM (η = 0) reproduces each sample's trajectory from its own
// conditioning, far closer than the mean trajectory (≈ 0.3) or another sample's (≈ 0.4) would be.
TEST(SGDrivePlanner, OverfitsAFewTrajectories) {
  torch::set_num_threads(1);  // small ops: threads only add waiting on a busy machine
  PlannerConfig c = testing::test_config(2);
  c.eta = 0;
  torch::manual_seed(0);
  SGDrivePlanner planner(c);
  const PlannerInputs in = testing::random_inputs(c, 4, 6);
  torch::manual_seed(1);
  const torch::Tensor future = torch::rand({4, c.poses, 3}) * 1.2 - 0.6;
  // Each step sees every sample 4 times (4 draws of t and ε): a less noisy gradient.
  PlannerInputs repeated = in;
  for (auto& g : repeated.states.groups) g = g.repeat({4, 1, 1});
  repeated.status = in.status.repeat({4, 1});
  repeated.history = in.history.repeat({4, 1});
  const torch::Tensor repeated_future = future.repeat({4, 1, 1});
  auto mean_loss = [&] {
    torch::NoGradGuard no_grad;
    double sum = 0;
    for (int i = 0; i < 20; ++i) sum += planner->loss(repeated, repeated_future).total.item<double>();
    return sum / 20;
  };
  const double before = mean_loss();
  const int steps = 400;
  const double lr = 5e-3;
  torch::optim::AdamW optimizer(planner->parameters(), torch::optim::AdamWOptions(lr).weight_decay(0));
  for (int step = 0; step < steps; ++step) {
    for (auto& group : optimizer.param_groups()) group.options().set_lr(lr * 0.5 * (1 + std::cos(M_PI * step / steps)));
    optimizer.zero_grad();
    planner->loss(repeated, repeated_future).total.backward();
    optimizer.step();
  }
  const double after = mean_loss();
  EXPECT_LT(after, before / 10) << before << " → " << after;
  const torch::Tensor sampled = planner->sample(in, at::detail::createCPUGenerator(0));
  EXPECT_LT((sampled - future).abs().mean().item<double>(), 0.1);
  for (int64_t i = 0; i < 4; ++i) {
    const torch::Tensor distances = (future - sampled[i]).abs().mean({1, 2});
    EXPECT_EQ(distances.argmin().item<int64_t>(), i) << distances;
  }
}

}  // namespace
}  // namespace sgdrive::planner
