// World-model config (presets, strict reading, §11 switches), the world-query encoder of
// docs/reference/sgdrive.md §4.2 and the query-embedding replacement of §3.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>

#include "common/error.h"
#include "model/world_model/world_queries.h"

namespace sgdrive::world_model {
namespace {

using G = QueryGroup;

WorldModelConfig parse(const std::string& json) {
  ConfigReader reader(nlohmann::json::parse(json), "test.json");
  WorldModelConfig c;
  read_config(reader, c);
  return c;
}

TEST(WorldModelConfig, PresetsHaveTheSpecSizes) {
  WorldModelConfig big = load_world_model_config("sgdrive-2b");
  EXPECT_EQ(big.hidden, 1536);
  EXPECT_EQ(big.queries.world_tokens(), 676);  // §4.1: 625 + 50 + 1
  EXPECT_EQ(big.queries.dream_tokens(), 675);
  EXPECT_EQ(big.encoder.layers, 4);
  EXPECT_EQ(big.encoder.heads, 8);
  EXPECT_EQ(big.occupancy.tokens(), 625);
  EXPECT_DOUBLE_EQ(big.loss_weights.agent, 0.1);
  EXPECT_DOUBLE_EQ(big.loss_weights.agent_future, 0.1);
  EXPECT_EQ(big.mask.mode, MaskMode::kStructured);
  WorldModelConfig small = load_world_model_config("tiny");
  EXPECT_EQ(small.queries.occ, small.occupancy.tokens());
  EXPECT_EQ(builtin_world_model_configs(), (std::vector<std::string>{"sgdrive-2b", "tiny"}));
  // tiny selects its agent queries from the pretrained tower's tokens, weighs the current agent
  // loss 1, tracks its future agent queries and keeps §7's 0.1 for their loss; the 2b preset keeps
  // the released heads.
  EXPECT_TRUE(small.agent.query_selection);
  EXPECT_TRUE(small.agent.future_selection);
  EXPECT_DOUBLE_EQ(small.agent.selection_suppression_m, 3);
  EXPECT_DOUBLE_EQ(small.loss_weights.agent, 1);
  EXPECT_DOUBLE_EQ(small.loss_weights.agent_future, 0.1);
  EXPECT_FALSE(big.agent.query_selection);
  EXPECT_FALSE(big.agent.future_selection);
}

TEST(WorldModelConfig, StrictReading) {
  EXPECT_EQ(parse(R"({"mask": {"mode": "causal"}, "occupancy": {"token_grid": 25}})").mask.mode, MaskMode::kCausal);
  EXPECT_EQ(parse(R"({"fusion_mode": "progressive"})").fusion_mode, FusionMode::kProgressive);
  // §7's one λ for both agent terms, unless the future one is set apart.
  EXPECT_DOUBLE_EQ(parse(R"({"loss_weights": {"agent": 2}})").loss_weights.agent_future, 2);
  const LossWeights apart = parse(R"({"loss_weights": {"agent": 2, "agent_future": 0.5}})").loss_weights;
  EXPECT_DOUBLE_EQ(apart.agent, 2);
  EXPECT_DOUBLE_EQ(apart.agent_future, 0.5);
  auto message = [](const std::string& json) {
    try {
      parse(json);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(R"({"hiden": 4})").find("hiden"), std::string::npos);
  EXPECT_NE(message(R"({"mask": {"mode": "blockwise"}})").find("mode"), std::string::npos);
  EXPECT_NE(message(R"({"fusion_mode": "sum"})").find("fusion_mode"), std::string::npos);
  EXPECT_NE(message(R"({"queries": {"occ_tokens": 100}})").find("token_grid"), std::string::npos);
  EXPECT_NE(message(R"({"encoder": {"heads": 7}})").find("heads"), std::string::npos);
  EXPECT_NE(message(R"({"occupancy": {"channels": [48]}})").find("channels"), std::string::npos);
  EXPECT_NE(message(R"({"loss_weights": {"agent": -1}})").find("agent"), std::string::npos);
  EXPECT_THROW(load_world_model_config("no-such-preset"), Error);
}

TEST(FusionMode, KeyGroupsPerPlannerLayer) {
  auto concat = fusion_key_groups(FusionMode::kConcat, 8);
  ASSERT_EQ(concat.size(), 8u);
  for (const auto& layer : concat) EXPECT_EQ(layer.size(), 5u);
  auto progressive = fusion_key_groups(FusionMode::kProgressive, 8);
  EXPECT_EQ(progressive[0], (std::vector<G>{G::kOcc}));
  EXPECT_EQ(progressive[3], (std::vector<G>{G::kOcc, G::kAgent}));
  EXPECT_EQ(progressive[4], (std::vector<G>{G::kOcc, G::kAgent, G::kGoal}));
  EXPECT_EQ(progressive[7].size(), 5u);
  auto dedicated = fusion_key_groups(FusionMode::kDedicated, 8);
  const std::vector<G> expected = {G::kOcc,         G::kAgent, G::kGoal,  G::kOccFuture,
                                   G::kAgentFuture, G::kOcc,   G::kAgent, G::kOccFuture};
  for (int i = 0; i < 8; ++i) EXPECT_EQ(dedicated[i], std::vector<G>{expected[i]});
  EXPECT_THROW(fusion_key_groups(FusionMode::kDedicated, 6), Error);
}

WorldModelConfig small_encoder_config() {
  WorldModelConfig c = load_world_model_config("tiny");
  c.hidden = 32;
  c.encoder.heads = 4;
  return c;
}

TEST(WorldQueryEncoder, OutputShapesAndInitialisation) {
  WorldModelConfig c = small_encoder_config();
  c.linear_init_std = kReleasedLinearStd;  // the tiny preset's base uses torch's default
  torch::manual_seed(0);
  WorldQueryEncoder encoder(c);
  EncodedQueries q = encoder->forward(torch::randn({3, 20, 32}), torch::randn({3, 11}), torch::randn({3, 12}));
  EXPECT_EQ(q.world.sizes(), (std::vector<int64_t>{3, c.queries.world_tokens(), 32}));
  EXPECT_EQ(q.dream.sizes(), (std::vector<int64_t>{3, c.queries.dream_tokens(), 32}));
  // §4.1 banks N(0, 0.02); §4.2 Linear N(0, 0.01) with zero bias (the MHA out_proj included);
  // the packed q/k/v projection keeps torch's Xavier default, far wider than 0.01.
  EXPECT_NEAR(encoder->world_queries.std().item<double>(), 0.02, 0.002);
  EXPECT_NEAR(encoder->ego_fusion->weight.std().item<double>(), 0.01, 0.001);
  EXPECT_EQ(encoder->ego_fusion->bias.abs().max().item<double>(), 0.0);
  auto* mha = encoder->world_stack->attention[0]->as<torch::nn::MultiheadAttention>();
  EXPECT_NEAR(mha->out_proj->weight.std().item<double>(), 0.01, 0.002);
  EXPECT_GT(mha->in_proj_weight.std().item<double>(), 0.1);

  // linear_init_std 0: torch's default, uniform ±1/√fan_in (std 1/√(3 · 64) for the 2d = 64 inputs).
  WorldModelConfig wide = c;
  wide.linear_init_std = 0;
  WorldQueryEncoder default_init(wide);
  EXPECT_NEAR(default_init->ego_fusion->weight.std().item<double>(), 1 / std::sqrt(3.0 * 64), 0.004);
  EXPECT_GT(default_init->ego_fusion->bias.abs().max().item<double>(), 0.0);

  c.queries.dream_world = false;
  WorldQueryEncoder current_only(c);
  EXPECT_FALSE(current_only->forward(torch::randn({1, 20, 32}), torch::randn({1, 11}), torch::randn({1, 12}))
                   .dream.defined());
}

TEST(WorldQueryEncoder, HistoryIsAddedAndEgoIsFused) {
  WorldModelConfig c = small_encoder_config();
  torch::manual_seed(0);
  WorldQueryEncoder encoder(c);
  torch::NoGradGuard no_grad;
  for (auto& p : encoder->parameters()) p.normal_(0, 0.2);  // away from the near-zero start
  const torch::Tensor visual = torch::randn({1, 20, 32}), ego = torch::randn({1, 11});
  const torch::Tensor h1 = torch::randn({1, 12}), h2 = torch::randn({1, 12});
  EncodedQueries a = encoder->forward(visual, ego, h1), b = encoder->forward(visual, ego, h2);
  // §4.2 step 3: q + MLP_hist(h) — the same shift for every query of both banks.
  const torch::Tensor shift = encoder->history_mlp->forward(h1) - encoder->history_mlp->forward(h2);
  EXPECT_TRUE(torch::allclose(a.world - b.world, shift.unsqueeze(1).expand_as(a.world), 1e-4, 1e-4));
  EXPECT_TRUE(torch::allclose(a.dream - b.dream, shift.unsqueeze(1).expand_as(a.dream), 1e-4, 1e-4));
  // Step 2: Linear(2d → d)(concat[q, MLP_ego(e)]): a new ego vector shifts every query by the
  // ego half of the projection applied to the change of MLP_ego(e).
  const torch::Tensor ego2 = torch::randn({1, 11});
  const torch::Tensor moved = encoder->forward(visual, ego2, h1).world - a.world;
  const torch::Tensor ego_half = encoder->ego_fusion->weight.narrow(1, 32, 32);
  const torch::Tensor ego_shift = torch::matmul(encoder->ego_mlp->forward(ego2) - encoder->ego_mlp->forward(ego), ego_half.t());
  EXPECT_GT(ego_shift.abs().max().item<double>(), 1e-3);
  EXPECT_TRUE(torch::allclose(moved, ego_shift.unsqueeze(1).expand_as(moved), 1e-4, 1e-4));
  EXPECT_THROW(encoder->forward(torch::randn({1, 20, 16}), ego, h1), Error);
}

TEST(WorldQueryEncoder, AgentSeedsMoveTheAgentRowsOnly) {
  // The encoder treats each query on its own (cross-attention to the visual tokens, per-query
  // MLPs, fusions), so seeds added to the agent rows of the bank change those rows alone.
  WorldModelConfig c = small_encoder_config();
  torch::manual_seed(0);
  WorldQueryEncoder encoder(c);
  torch::NoGradGuard no_grad;
  const torch::Tensor visual = torch::randn({2, 20, 32}), ego = torch::randn({2, 11}), h = torch::randn({2, 12});
  const int64_t occ = c.queries.occ, agents = c.queries.agent;
  const EncodedQueries plain = encoder->forward(visual, ego, h);
  const EncodedQueries zero = encoder->forward(visual, ego, h, torch::zeros({2, agents, 32}));
  const EncodedQueries seeded = encoder->forward(visual, ego, h, torch::randn({2, agents, 32}));
  EXPECT_TRUE(torch::allclose(zero.world, plain.world, 1e-5, 1e-5));
  const torch::Tensor moved = (seeded.world - plain.world).abs().amax({0, 2});  // per query row
  EXPECT_LT(moved.narrow(0, 0, occ).max().item<double>(), 1e-5);
  EXPECT_GT(moved.narrow(0, occ, agents).min().item<double>(), 1e-3);
  EXPECT_LT(moved.narrow(0, occ + agents, c.queries.goal).max().item<double>(), 1e-5);
  EXPECT_TRUE(torch::allclose(seeded.dream, plain.dream, 1e-5, 1e-5));
  EXPECT_THROW(encoder->forward(visual, ego, h, torch::zeros({1, agents, 32})), Error);
  // seed_dream (future_selection): the dream bank's agent rows get the same seeds, its occupancy
  // rows stay.
  const torch::Tensor seeds = torch::randn({2, agents, 32});
  const EncodedQueries both = encoder->forward(visual, ego, h, seeds, true);
  EXPECT_TRUE(torch::allclose(both.world, encoder->forward(visual, ego, h, seeds).world, 1e-6, 1e-6));
  const torch::Tensor dream_moved = (both.dream - plain.dream).abs().amax({0, 2});
  EXPECT_LT(dream_moved.narrow(0, 0, occ).max().item<double>(), 1e-5);
  EXPECT_GT(dream_moved.narrow(0, occ, agents).min().item<double>(), 1e-3);
}

TEST(QueryEmbeddings, ReplacedAtTheQuerySlotsOnly) {
  const torch::Tensor embeddings = torch::randn({2, 6, 4}, torch::requires_grad());
  const torch::Tensor queries = torch::randn({2, 2, 4}, torch::requires_grad());
  QueryLayout a, b;
  a[G::kOcc] = {1, 2};
  a[G::kAgent] = {2, 3};
  b[G::kOcc] = {3, 4};
  b[G::kAgent] = {4, 5};
  for (QueryLayout* l : {&a, &b})
    for (G g : {G::kGoal, G::kOccFuture, G::kAgentFuture}) (*l)[g] = {(*l)[G::kAgent].end, (*l)[G::kAgent].end};
  const torch::Tensor positions = query_positions({a, b});
  EXPECT_TRUE(torch::equal(positions, torch::tensor({1, 2, 3, 4}, torch::kLong).view({2, 2})));
  const torch::Tensor out = replace_query_embeddings(embeddings, positions, queries);
  EXPECT_TRUE(torch::equal(out[0][1], queries[0][0]));
  EXPECT_TRUE(torch::equal(out[1][4], queries[1][1]));
  EXPECT_TRUE(torch::equal(out[0][0], embeddings[0][0]));
  EXPECT_TRUE(torch::equal(out[1][5], embeddings[1][5]));
  // ×0: no gradient reaches the query tokens' own embeddings (§3).
  out.sum().backward();
  EXPECT_EQ(embeddings.grad()[0][1].abs().sum().item<float>(), 0);
  EXPECT_EQ(embeddings.grad()[1][3].abs().sum().item<float>(), 0);
  EXPECT_EQ(embeddings.grad()[0][0].sum().item<float>(), 4);
  EXPECT_EQ(queries.grad().sum().item<float>(), 16);

  QueryCounts counts{1, 1, 0, false};
  QueryStates states = gather_query_states(out, positions, counts);
  EXPECT_TRUE(torch::equal(states[G::kAgent][1][0], queries[1][1]));
  EXPECT_FALSE(states[G::kGoal].defined());
}

}  // namespace
}  // namespace sgdrive::world_model
