// The occupancy, agent and goal heads of docs/reference/sgdrive.md §6 and their losses, on hand-made tensors whose
// loss values are worked out here from the definitions.
#include <ATen/CPUGeneratorImpl.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <numeric>
#include <set>

#include "common/error.h"
#include "common/presets.h"
#include "model/world_model/image_object_head.h"
#include "model/world_model/sgdrive.h"
#include "model/world_model/world_heads.h"

namespace sgdrive::world_model {
namespace {

double softplus(double x) { return std::log1p(std::exp(x)); }  // −log σ(−x)

int64_t parameter_count(torch::nn::Module& m) {
  int64_t n = 0;
  for (const auto& p : m.parameters()) n += p.numel();
  return n;
}

torch::Generator generator(uint64_t seed) { return at::detail::createCPUGenerator(seed); }

WorldModelConfig tiny() { return load_world_model_config("tiny"); }

// ---- occupancy ----

TEST(OccupancyDecoder, OutputShapeAndChannelOrder) {
  OccupancyDecoderConfig c = tiny().occupancy;
  c.out_x = 20;  // X ≠ Y so a transposed output would show
  c.out_y = 12;
  c.out_z = 3;
  torch::manual_seed(0);
  OccupancyDecoder decoder(64, c);
  // A zero output conv with bias[c] = c makes every voxel's logits its own channel index: the
  // logit of class k at height z must be channel k·Z + z (§6.1 step 8).
  {
    torch::NoGradGuard no_grad;
    decoder->conv_out->weight.zero_();
    decoder->conv_out->bias.copy_(torch::arange(2 * c.out_z, torch::kFloat32));
  }
  torch::Tensor out = decoder->forward(torch::randn({2, c.tokens(), 64}));
  ASSERT_EQ(out.sizes(), (std::vector<int64_t>{2, 2, 20, 12, 3}));
  for (int k = 0; k < 2; ++k)
    for (int z = 0; z < 3; ++z) {
      EXPECT_FLOAT_EQ(out[1][k][19][11][z].item<float>(), k * 3 + z);
      EXPECT_FLOAT_EQ(out[0][k][0][5][z].item<float>(), k * 3 + z);
    }
}

TEST(OccupancyDecoder, TinyPresetShape) {
  WorldModelConfig c = tiny();
  torch::manual_seed(0);
  OccupancyDecoder decoder(c.hidden, c.occupancy);
  torch::Tensor out = decoder->forward(torch::randn({1, c.queries.occ, c.hidden}));
  EXPECT_EQ(out.sizes(), (std::vector<int64_t>{1, 2, c.occupancy.out_x, c.occupancy.out_y, c.occupancy.out_z}));
}

TEST(OccupancyDecoder, VoxelPriorStartsAtTheTrainLogOdds) {
  OccupancyDecoderConfig c = tiny().occupancy;
  c.out_x = 2, c.out_y = 1, c.out_z = 2;
  c.voxel_prior = true;
  torch::manual_seed(0);
  OccupancyDecoder decoder(32, c);
  const torch::Tensor tokens = torch::randn({1, c.tokens(), 32});
  const torch::Tensor before = decoder->forward(tokens).detach();
  // Voxels occupied in 0, 1, 2 and 3 of 3 train grids: f = 1/5, 2/5, 3/5, 4/5 (one added to each
  // count, two to the grids).
  const OccupancyLossConfig loss{0.01, 0.99, 2};
  set_voxel_prior(*decoder, torch::tensor({0, 1, 2, 3}).view({2, 1, 2}), 3, loss);
  const torch::Tensor shift = decoder->forward(tokens).detach() - before;
  const double f[4] = {0.2, 0.4, 0.6, 0.8};
  for (int v = 0; v < 4; ++v) {
    const int x = v / 2, z = v % 2;
    EXPECT_NEAR(shift[0][1][x][0][z].item<double>(), std::log(0.99 * f[v] / (0.01 * (1 - f[v]))), 1e-5);
    EXPECT_EQ(shift[0][0][x][0][z].item<double>(), 0);  // the free logit is left alone
  }
  // With the decoder's own logits at 0, p(occupied) crosses the threshold exactly at f = ½.
  const double p_half = 1 / (1 + 0.01 * 0.5 / (0.99 * 0.5));
  EXPECT_NEAR(p_half, occupied_threshold(loss), 1e-12);
  EXPECT_THROW(set_voxel_prior(*decoder, torch::zeros({2, 2, 2}), 3, loss), Error);
  OccupancyDecoderConfig off = c;
  off.voxel_prior = false;
  OccupancyDecoder without(32, off);
  EXPECT_FALSE(without->voxel_prior.defined());
  EXPECT_THROW(set_voxel_prior(*without, torch::zeros({2, 1, 2}), 3, loss), Error);
}

// One sample, X = Y = 1, Z = n: voxel logits given as (free, occupied) pairs.
torch::Tensor voxel_logits(const std::vector<std::pair<double, double>>& v) {
  torch::Tensor t = torch::empty({1, 2, 1, 1, static_cast<int64_t>(v.size())}, torch::kFloat64);
  for (size_t z = 0; z < v.size(); ++z) {
    t[0][0][0][0][z] = v[z].first;
    t[0][1][0][0][z] = v[z].second;
  }
  return t;
}
torch::Tensor voxel_target(const std::vector<int>& labels) {
  return torch::tensor(std::vector<int64_t>(labels.begin(), labels.end())).view({1, 1, 1, -1});
}

// −log softmax at the true class, and the two-sigmoid BCE against the one-hot target.
double nll(std::pair<double, double> l, int label) {
  return label ? softplus(l.first - l.second) : softplus(l.second - l.first);
}
double bce_pair(std::pair<double, double> l, int label) {
  return label ? softplus(l.first) + softplus(-l.second) : softplus(-l.first) + softplus(l.second);
}

TEST(OccupancyLoss, WeightedCrossEntropyAndBceByHand) {
  const std::vector<std::pair<double, double>> v = {{2, 0}, {0, 1}};
  auto gen = generator(1);
  OccupancyLoss loss = occupancy_loss(voxel_logits(v), voxel_target({0, 1}), OccupancyLossConfig{}, gen);
  // CE weighted mean: (0.01·nll(free) + 0.99·nll(occupied)) / (0.01 + 0.99).
  EXPECT_NEAR(loss.ce.item<double>(), 0.01 * nll(v[0], 0) + 0.99 * nll(v[1], 1), 1e-12);
  // 1 occupied, 1 free: min(2·1, 1) = 1 free voxel, so both voxels; 4 sigmoid terms averaged.
  EXPECT_NEAR(loss.bce.item<double>(), (bce_pair(v[0], 0) + bce_pair(v[1], 1)) / 4, 1e-12);
  EXPECT_NEAR(loss.total.item<double>(), loss.ce.item<double>() + loss.bce.item<double>(), 1e-12);
}

TEST(OccupancyLoss, ThresholdUndoesTheClassWeights) {
  // A voxel occupied in half of the scenes: the weighted CE −½·w_o·log q − ½·w_f·log(1 − q) is least
  // at q = w_o / (w_o + w_f), which is where p = ½ must land.
  OccupancyLossConfig released;  // free 0.01, occupied 0.99
  EXPECT_DOUBLE_EQ(occupied_threshold(released), 0.99);
  OccupancyLossConfig even{1, 1, 2};
  EXPECT_DOUBLE_EQ(occupied_threshold(even), 0.5);
  OccupancyLossConfig c{0.2, 0.6, 2};
  auto weighted_ce = [&](double q) { return -0.5 * c.occupied_weight * std::log(q) - 0.5 * c.free_weight * std::log(1 - q); };
  const double t = occupied_threshold(c);
  EXPECT_DOUBLE_EQ(t, 0.75);
  EXPECT_LT(weighted_ce(t), weighted_ce(t - 1e-3));
  EXPECT_LT(weighted_ce(t), weighted_ce(t + 1e-3));
}

TEST(OccupancyLoss, AllFreeGridSkipsTheBce) {
  const std::vector<std::pair<double, double>> v = {{1, -1}, {0.5, 0.2}, {-1, 2}};
  auto gen = generator(1);
  OccupancyLoss loss = occupancy_loss(voxel_logits(v), voxel_target({0, 0, 0}), OccupancyLossConfig{}, gen);
  EXPECT_EQ(loss.bce.item<double>(), 0.0);
  // Every voxel has the free weight, so the weighted mean is the plain mean.
  EXPECT_NEAR(loss.ce.item<double>(), (nll(v[0], 0) + nll(v[1], 0) + nll(v[2], 0)) / 3, 1e-12);
  EXPECT_TRUE(std::isfinite(loss.total.item<double>()));
}

TEST(OccupancyLoss, BceSamplesTwoFreeVoxelsPerOccupiedOne) {
  // 1 occupied voxel and 6 free ones with distinct logits: the BCE must be the average over the
  // occupied voxel and some 2 of the free ones; which 2 follows the generator's seed.
  std::vector<std::pair<double, double>> v = {{0.3, 1.2}};
  for (int i = 0; i < 6; ++i) v.push_back({0.1 * i, -0.37 * i * i});
  const std::vector<int> labels = {1, 0, 0, 0, 0, 0, 0};
  std::set<long> possible;  // rounded values of every 2-subset
  for (int a = 1; a < 7; ++a)
    for (int b = a + 1; b < 7; ++b)
      possible.insert(std::lround(1e9 * (bce_pair(v[0], 1) + bce_pair(v[a], 0) + bce_pair(v[b], 0)) / 6));
  std::set<long> seen;
  for (uint64_t seed = 0; seed < 20; ++seed) {
    auto gen = generator(seed);
    double bce = occupancy_loss(voxel_logits(v), voxel_target(labels), OccupancyLossConfig{}, gen).bce.item<double>();
    EXPECT_TRUE(possible.count(std::lround(1e9 * bce))) << bce;
    seen.insert(std::lround(1e9 * bce));
    auto again = generator(seed);
    EXPECT_EQ(occupancy_loss(voxel_logits(v), voxel_target(labels), OccupancyLossConfig{}, again).bce.item<double>(),
              bce);
  }
  EXPECT_GT(seen.size(), 3u);  // the subset is random, not always the same voxels
}

// Two ranks simulated in one process, for the losses' share of a distributed batch (loss_share.h):
// a first pass records what each rank hands to every collective, a second one hands back the sums
// and the gathered values a real job would.
struct SimulatedRanks {
  std::vector<std::vector<std::vector<double>>> sums;      // [call][rank]
  std::vector<std::vector<std::vector<int64_t>>> gathers;  // [call][rank]
  LossShare share(int rank, bool record) {
    auto sum_call = std::make_shared<size_t>(0), gather_call = std::make_shared<size_t>(0);
    LossShare s;
    s.rank = rank;
    s.ranks = 2;
    s.sum_over_ranks = [=](const std::vector<double>& v) {
      const size_t call = (*sum_call)++;
      if (record) {
        sums.resize(std::max(sums.size(), call + 1), std::vector<std::vector<double>>(2));
        sums[call][size_t(rank)] = v;
        return v;
      }
      std::vector<double> total(v.size(), 0);
      for (const auto& part : sums[call])
        for (size_t i = 0; i < v.size(); ++i) total[i] += part[i];
      return total;
    };
    s.gather = [=](const std::vector<int64_t>& v) {
      const size_t call = (*gather_call)++;
      if (record) {
        gathers.resize(std::max(gathers.size(), call + 1), std::vector<std::vector<int64_t>>(2));
        gathers[call][size_t(rank)] = v;
        return std::vector<std::vector<int64_t>>{v};
      }
      return gathers[call];
    };
    return s;
  }
};

TEST(OccupancyLoss, TwoRanksHalvesAverageToTheWholeBatch) {
  // Two samples of 12 voxels with different occupied counts, so the halves' normalisers differ.
  auto gen = generator(3);
  const torch::Tensor logits = torch::randn({2, 2, 1, 3, 4}, gen, torch::kFloat64);
  const torch::Tensor target = torch::tensor({1, 0, 0, 0, 1, 1, 0, 0, 0, 0, 0, 0,  //
                                              0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0})
                                   .view({2, 1, 3, 4});
  auto whole_gen = generator(7);
  const OccupancyLoss whole = occupancy_loss(logits, target, OccupancyLossConfig{}, whole_gen);
  SimulatedRanks ranks;
  for (int r = 0; r < 2; ++r) {
    auto g = generator(7);
    occupancy_loss(logits.narrow(0, r, 1), target.narrow(0, r, 1), {}, g, ranks.share(r, true));
  }
  double ce = 0, bce = 0;
  for (int r = 0; r < 2; ++r) {
    auto g = generator(7);  // every rank's generator is where the one-process one is
    const OccupancyLoss half = occupancy_loss(logits.narrow(0, r, 1), target.narrow(0, r, 1), {}, g, ranks.share(r, false));
    ce += half.ce.item<double>() / 2;
    bce += half.bce.item<double>() / 2;
  }
  EXPECT_NEAR(ce, whole.ce.item<double>(), 1e-12);
  EXPECT_NEAR(bce, whole.bce.item<double>(), 1e-12);  // the same free voxels, drawn over the whole batch
  EXPECT_GT(whole.bce.item<double>(), 0);
}

TEST(OccupancyLoss, RejectsBadShapesAndLabels) {
  auto gen = generator(0);
  EXPECT_THROW(occupancy_loss(torch::zeros({1, 3, 1, 1, 2}), torch::zeros({1, 1, 1, 2}, torch::kLong), {}, gen), Error);
  EXPECT_THROW(occupancy_loss(torch::zeros({1, 2, 1, 1, 2}), voxel_target({0, 2}), {}, gen), Error);
}

// ---- agents ----

AgentTruth truth(const std::vector<int64_t>& labels, const std::vector<std::array<float, 7>>& boxes) {
  AgentTruth t{torch::tensor(labels, torch::kLong).view({-1}), torch::zeros({static_cast<int64_t>(boxes.size()), 7})};
  for (size_t i = 0; i < boxes.size(); ++i)
    for (int k = 0; k < 7; ++k) t.boxes[i][k] = boxes[i][k];
  return t;
}

// Brute force of §6.2's matching cost over every injective query → truth assignment.
double brute_force_cost(const torch::Tensor& logits, const torch::Tensor& boxes, const AgentTruth& t) {
  const int Q = logits.size(0), n = t.labels.size(0);
  auto cost = [&](int q, int g) {
    double denom = 0;
    for (int c = 0; c < 3; ++c) denom += std::exp(logits[q][c].item<double>());
    const double ce = -std::log(std::exp(logits[q][t.labels[g].item<int64_t>()].item<double>()) / denom);
    const double l1 = std::abs(boxes[q][0].item<double>() - t.boxes[g][0].item<double>()) +
                      std::abs(boxes[q][1].item<double>() - t.boxes[g][1].item<double>());
    return 10 * ce + 0.5 * l1;
  };
  // Permute the larger side; pair its first min(Q, n) entries with the smaller side.
  const int big = std::max(Q, n), small = std::min(Q, n);
  std::vector<int> order(big);
  std::iota(order.begin(), order.end(), 0);
  double best = INFINITY;
  do {
    double total = 0;
    for (int i = 0; i < small; ++i) total += Q >= n ? cost(order[i], i) : cost(i, order[i]);
    best = std::min(best, total);
  } while (std::next_permutation(order.begin(), order.end()));
  return small == 0 ? 0 : best;
}

TEST(AgentMatching, EqualsBruteForce) {
  torch::manual_seed(7);
  AgentLossConfig config;
  for (int trial = 0; trial < 30; ++trial) {
    const int Q = 1 + trial % 5, n = trial % 6;
    torch::Tensor logits = torch::randn({Q, 4}, torch::kFloat64) * 2;
    torch::Tensor boxes = torch::randn({Q, 7}, torch::kFloat64) * 5;
    std::vector<int64_t> labels;
    std::vector<std::array<float, 7>> gt;
    for (int g = 0; g < n; ++g) {
      labels.push_back((g * 7 + trial) % 3);
      std::array<float, 7> b{};
      for (float& x : b) x = torch::randn({1}).item<float>() * 5;
      gt.push_back(b);
    }
    AgentTruth t = truth(labels, gt);
    auto pairs = match_agents(logits, boxes, t, config);
    ASSERT_EQ(static_cast<int>(pairs.size()), std::min(Q, n));
    double total = 0;
    std::set<int> rows, cols;
    for (auto [q, g] : pairs) {
      rows.insert(q);
      cols.insert(g);
      total += brute_force_cost(logits.narrow(0, q, 1), boxes.narrow(0, q, 1),
                                AgentTruth{t.labels.narrow(0, g, 1), t.boxes.narrow(0, g, 1)});
    }
    EXPECT_EQ(rows.size(), pairs.size());
    EXPECT_EQ(cols.size(), pairs.size());
    EXPECT_NEAR(total, brute_force_cost(logits, boxes, t), 1e-5) << "Q " << Q << " n " << n;
  }
}

TEST(AgentMatching, NoObjectLogitDecidesOnlyWhenAsked) {
  // Both queries rank the real classes alike (vehicle above the others by 1 logit), but query 0 is
  // sure it holds nothing (no-object logit 5), query 1 is not (0).
  const torch::Tensor logits = torch::tensor({{1.0, 0.0, 0.0, 5.0}, {1.0, 0.0, 0.0, 0.0}}, torch::kFloat64);
  const torch::Tensor boxes = torch::zeros({2, 7}, torch::kFloat64);
  boxes[0][0] = 9.5;  // |Δ| 0.5 from the truth: query 0 wins the released cost's tie of class costs
  boxes[1][0] = 11;   // |Δ| 1
  const AgentTruth t = truth({0}, {{10, 0, 0, 0, 0, 0, 0}});
  AgentLossConfig released;
  EXPECT_EQ(match_agents(logits, boxes, t, released), (std::vector<std::pair<int, int>>{{0, 0}}));
  // Over 4 classes: query 0 costs 10 · −log(e/(e+2+e⁵)) ≈ 40.3 + 0.25, query 1 10 · −log(e/(e+3)) ≈ 7.4 + 0.5.
  AgentLossConfig objectness;
  objectness.match_no_object = true;
  EXPECT_EQ(match_agents(logits, boxes, t, objectness), (std::vector<std::pair<int, int>>{{1, 0}}));
}

// Softmax NLL over all 4 classes at `label`.
double nll4(const std::vector<double>& l, int label) {
  double denom = 0;
  for (double x : l) denom += std::exp(x);
  return -std::log(std::exp(l[label]) / denom);
}

AgentPrediction prediction(const std::vector<std::vector<double>>& logits, const std::vector<std::array<float, 7>>& boxes) {
  AgentPrediction p{torch::zeros({1, static_cast<int64_t>(logits.size()), 4}, torch::kFloat64),
                    torch::zeros({1, static_cast<int64_t>(boxes.size()), 7}, torch::kFloat64)};
  for (size_t q = 0; q < logits.size(); ++q)
    for (int k = 0; k < 4; ++k) p.logits[0][q][k] = logits[q][k];
  for (size_t q = 0; q < boxes.size(); ++q)
    for (int k = 0; k < 7; ++k) p.boxes[0][q][k] = boxes[q][k];
  return p;
}

TEST(AgentLoss, EmptyGroundTruthIsAllNoObject) {
  const std::vector<std::vector<double>> l = {{1, 0, 0, 2}, {0, 3, 0, -1}, {0.5, 0.5, 0.5, 0.5}};
  AgentPrediction p = prediction(l, {{}, {}, {}});
  AgentLoss loss = agent_loss(p, {truth({}, {})}, AgentLossConfig{});
  // Every query takes no-object (weight 0.1 each): the weighted mean is the plain mean.
  EXPECT_NEAR(loss.ce.item<double>(), (nll4(l[0], 3) + nll4(l[1], 3) + nll4(l[2], 3)) / 3, 1e-12);
  EXPECT_EQ(loss.l1.item<double>(), 0.0);
}

TEST(AgentLoss, TwoRanksHalvesAverageToTheWholeBatch) {
  // Sample 0 holds one truth, sample 1 none: the CE weights and the L1's truth count differ by half.
  const std::vector<std::vector<double>> l0 = {{0.2, 0.1, 0, 1}, {0, 2, 0.5, 0}}, l1 = {{1, 0, 0, 2}, {0, 3, 0, -1}};
  const AgentPrediction a = prediction(l0, {{30, -15, 0, 4, 2, 1.5, 0}, {10.5, 1.5, 0.2, 0.8, 0.6, 1.7, 0.3}});
  const AgentPrediction b = prediction(l1, {{5, 5, 0, 1, 1, 1, 0}, {8, -3, 0, 1, 1, 1, 0}});
  const AgentPrediction both{torch::cat({a.logits, b.logits}), torch::cat({a.boxes, b.boxes})};
  const AgentTruth with = truth({1}, {{10, 2, 0, 0.5, 0.5, 1.8, -0.1}}), without = truth({}, {});
  const AgentLoss whole = agent_loss(both, {with, without}, AgentLossConfig{});
  SimulatedRanks ranks;
  agent_loss(a, {with}, AgentLossConfig{}, ranks.share(0, true));
  agent_loss(b, {without}, AgentLossConfig{}, ranks.share(1, true));
  const AgentLoss h0 = agent_loss(a, {with}, AgentLossConfig{}, ranks.share(0, false));
  const AgentLoss h1 = agent_loss(b, {without}, AgentLossConfig{}, ranks.share(1, false));
  EXPECT_NEAR((h0.ce.item<double>() + h1.ce.item<double>()) / 2, whole.ce.item<double>(), 1e-12);
  EXPECT_NEAR((h0.l1.item<double>() + h1.l1.item<double>()) / 2, whole.l1.item<double>(), 1e-12);
  EXPECT_GT(whole.l1.item<double>(), 0);
}

TEST(AgentLoss, MatchedCrossEntropyAndL1ByHand) {
  // Query 1 sits on the truth (a pedestrian at (10, 2)) and favours its class; query 0 is far away.
  const std::vector<std::vector<double>> l = {{0.2, 0.1, 0, 1}, {0, 2, 0.5, 0}};
  AgentPrediction p = prediction(l, {{30, -15, 0, 4, 2, 1.5, 0}, {10.5, 1.5, 0.2, 0.8, 0.6, 1.7, 0.3}});
  const std::array<float, 7> gt = {10, 2, 0, 0.5, 0.5, 1.8, -0.1};
  AgentLoss loss = agent_loss(p, {truth({1}, {gt})}, AgentLossConfig{});
  // Query 1 → class 1 (weight 1); query 0 → no object (weight 0.1).
  EXPECT_NEAR(loss.ce.item<double>(), (1.0 * nll4(l[1], 1) + 0.1 * nll4(l[0], 3)) / 1.1, 1e-12);
  // |Δ| over the 7 dims of query 1, divided by 1 truth.
  const double l1 = 0.5 + 0.5 + 0.2 + 0.3 + 0.1 + 0.1 + 0.4;
  EXPECT_NEAR(loss.l1.item<double>(), l1, 1e-6);
  EXPECT_NEAR(loss.total.item<double>(), loss.ce.item<double>() + l1, 1e-6);
}

TEST(AgentHead, SquashesTheBoxIntoItsRanges) {
  AgentHeadConfig c = tiny().agent;
  torch::manual_seed(1);
  AgentHead head(32, c);
  {
    torch::NoGradGuard no_grad;
    for (auto& p : head->parameters()) p.normal_(0, 1);  // large outputs, so tanh saturates
  }
  AgentPrediction p = head->forward(torch::randn({2, 5, 32}) * 10);
  ASSERT_EQ(p.boxes.sizes(), (std::vector<int64_t>{2, 5, 7}));
  ASSERT_EQ(p.logits.sizes(), (std::vector<int64_t>{2, 5, 4}));
  const torch::Tensor b = p.boxes.detach();
  EXPECT_TRUE((b.select(2, 0) >= 0).all().item<bool>() && (b.select(2, 0) <= 32).all().item<bool>());
  EXPECT_TRUE((b.select(2, 1).abs() <= 20).all().item<bool>());
  EXPECT_TRUE((b.select(2, 6).abs() <= M_PI + 1e-6).all().item<bool>());
  EXPECT_GT(b.narrow(2, 2, 4).abs().max().item<float>(), 32);  // z, l, w, h are not squashed
}

TEST(AgentHead, ReferencedCentresStayWithinTheOffset) {
  AgentHeadConfig c = tiny().agent;
  c.query_selection = true;
  c.reference_offset_m = 3;
  torch::manual_seed(1);
  AgentHead head(32, c);
  const torch::Tensor tokens = torch::randn({2, 5, 32}) * 10, references = torch::randn({2, 5, 2}) * 20;
  {
    torch::NoGradGuard no_grad;
    for (auto& p : head->parameters()) p.normal_(0, 1);  // tanh saturates
  }
  const torch::Tensor centre = head->forward(tokens, references).boxes.detach().narrow(2, 0, 2);
  EXPECT_TRUE(((centre - references).abs() <= 3 + 1e-4).all().item<bool>());
  EXPECT_GT((centre - references).abs().max().item<double>(), 2.9);
  {
    torch::NoGradGuard no_grad;  // raw centre outputs 0: exactly at the references
    auto* last = head->state_mlp[head->state_mlp->size() - 1]->as<torch::nn::Linear>();
    last->weight.zero_();
    last->bias.zero_();
  }
  EXPECT_TRUE(torch::allclose(head->forward(tokens, references).boxes.narrow(2, 0, 2), references));
  EXPECT_THROW(head->forward(tokens, torch::zeros({2, 4, 2})), Error);
}

// A head on 3-d tokens whose no-object logit is −token[0] (the others 0) and whose centre is
// (token[1], token[2]) · 10 m / 10: objectness rises with token[0].
ImageObjectHead hand_set_head() {
  ImageObjectHead head(3);
  torch::NoGradGuard no_grad;
  head->linear->weight.zero_();
  head->linear->bias.zero_();
  head->linear->weight[3][0] = -1;
  head->linear->weight[4][1] = head->linear->weight[5][2] = 0.1;
  return head;
}

TEST(QuerySelection, TheMostAgentLikeTokensAndTheirProposedCentres) {
  ImageObjectHead head = hand_set_head();
  const torch::Tensor newest = torch::tensor({0.1, 1.0, 2.0, 3.0, 4.0, 5.0, -1.0, 6.0, 7.0, 2.0, 8.0, 9.0}).view({1, 4, 3});
  const SelectedTokens s = select_agent_tokens(*head, newest, 2);
  EXPECT_TRUE(torch::equal(s.seeds, newest.index({torch::indexing::Slice(), torch::tensor({1, 3})})));
  EXPECT_TRUE(torch::allclose(s.references, torch::tensor({4.0, 5.0, 8.0, 9.0}).view({1, 2, 2}), 1e-5, 1e-5));
  EXPECT_FALSE(s.references.requires_grad());
  EXPECT_THROW(select_agent_tokens(*head, newest, 5), Error);
}

TEST(QuerySelection, SuppressionSkipsProposalsNearABetterOne) {
  ImageObjectHead head = hand_set_head();
  // Objectness order t0, t1, t2, t3; t1 proposes a centre 1 m from t0's.
  const torch::Tensor newest =
      torch::tensor({3.0, 10.0, 0.0, 2.0, 10.0, 1.0, 1.0, 20.0, 0.0, 0.0, 30.0, 0.0}).view({1, 4, 3});
  auto chosen = [&](int64_t count, double radius) {
    const torch::Tensor x = select_agent_tokens(*head, newest, count, radius).references.select(2, 0).round();
    return std::vector<float>(x.data_ptr<float>(), x.data_ptr<float>() + count);
  };
  EXPECT_EQ(chosen(2, 0), (std::vector<float>{10, 10}));  // off: the top two
  EXPECT_EQ(chosen(2, 2), (std::vector<float>{10, 20}));  // t1 is passed over
  EXPECT_EQ(chosen(2, 0.5), (std::vector<float>{10, 10}));  // 1 m apart: both kept
  EXPECT_EQ(chosen(4, 2), (std::vector<float>{10, 20, 30, 10}));  // the passed-over fill what is left
  EXPECT_EQ(chosen(2, 15), (std::vector<float>{10, 30}));  // t1 and t2 within 15 m of t0
}

TEST(QuerySelection, FutureQueriesStartFromTheCurrentPredictionsMovedByTheEgo) {
  // An ego driving at (5, 1) m/s moves 5 m forward and 1 m left in 1 s, twice that in 2 s. The
  // ego vector's last two entries are vx, vy.
  torch::Tensor ego = torch::zeros({1, 11});
  ego[0][9] = 5, ego[0][10] = 1;
  EXPECT_TRUE(torch::allclose(ego_displacement(ego, 2), torch::tensor({10.0f, 2.0f}).view({1, 2})));
  // With the future head's outputs zeroed (tanh 0: no offset; no logit change), each future
  // query predicts the current query of the same index: its class logits, its centre 5 m nearer
  // and 1 m further right.
  WorldModelConfig c = tiny();
  c.agent.future_selection = true;
  torch::manual_seed(3);
  WorldHeads heads(c);
  torch::NoGradGuard no_grad;
  for (torch::nn::Sequential mlp : {heads->agent_future->state_mlp, heads->agent_future->class_mlp}) {
    auto& last = *mlp->children().back()->as<torch::nn::Linear>();
    last.weight.zero_(), last.bias.zero_();
  }
  const int64_t Q = c.queries.world_tokens() + c.queries.dream_tokens();
  QueryStates states = gather_query_states(torch::randn({1, Q, c.hidden}), torch::arange(Q).view({1, Q}), c.queries);
  states.agent_references = torch::rand({1, c.queries.agent, 2}) * 20;
  states.ego_displacement = ego_displacement(ego, 1);
  const WorldPredictions p = heads->forward(states);
  const torch::Tensor now = p.agent.boxes.narrow(2, 0, 2), later = p.agent_future.boxes.narrow(2, 0, 2);
  EXPECT_TRUE(torch::allclose(later, now - torch::tensor({5.0f, 1.0f}), 1e-5, 1e-5));
  EXPECT_TRUE(torch::allclose(p.agent_future.logits, p.agent.logits));
  EXPECT_FALSE(torch::allclose(now, states.agent_references, 1e-3, 1e-3));  // the head's own centres, not the proposals
}

TEST(AgentTruth, FromTargets) {
  AgentTarget a;
  a.label = 2;
  a.box = {1, 2, 3, 4, 5, 6, 7};
  AgentTruth t = agent_truth({a, a});
  EXPECT_EQ(t.labels.sizes(), (std::vector<int64_t>{2}));
  EXPECT_EQ(t.labels[1].item<int64_t>(), 2);
  EXPECT_FLOAT_EQ(t.boxes[1][6].item<float>(), 7);
  EXPECT_EQ(agent_truth({}).boxes.sizes(), (std::vector<int64_t>{0, 7}));
}

// ---- goal ----

TEST(GoalLoss, L1MeanByHand) {
  torch::Tensor pred = torch::tensor({1.0, 2.0, 3.0, 4.0}).view({2, 2});
  torch::Tensor target = torch::tensor({0.0, 0.0, 5.0, 5.0}).view({2, 2});
  EXPECT_NEAR(goal_loss(pred, target).item<double>(), (1 + 2 + 2 + 1) / 4.0, 1e-12);
  EXPECT_THROW(goal_loss(pred, torch::zeros({2, 3})), Error);
}

TEST(ImageObjectLoss, WeightedCrossEntropyAndObjectCellL1ByHand) {
  // Cell 0 holds a vehicle (logits 2, 0, 0, 0), cell 1 nothing (logits all 0, weight 0.1).
  ImageObjectPrediction p{torch::tensor({2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0}).view({1, 2, 4}),
                          torch::tensor({12.0, -3.0, 100.0, 100.0}).view({1, 2, 2})};
  const torch::Tensor labels = torch::tensor({int64_t(0), int64_t(3)}).view({1, 2});
  const torch::Tensor centres = torch::tensor({10.0, 0.0, 0.0, 0.0}).view({1, 2, 2});
  const ImageObjectLoss l = image_object_loss(p, labels, centres, 0.1);
  const double vehicle = -std::log(std::exp(2.0) / (std::exp(2.0) + 3)), empty = std::log(4.0);
  EXPECT_NEAR(l.ce.item<double>(), (vehicle + 0.1 * empty) / 1.1, 1e-6);
  EXPECT_NEAR(l.l1.item<double>(), (2 + 3) / 10.0, 1e-6);  // the empty cell's centre does not count
  EXPECT_NEAR(l.total.item<double>(), l.ce.item<double>() + l.l1.item<double>(), 1e-6);
  // No object cell: no L1.
  EXPECT_EQ(image_object_loss(p, torch::full({1, 2}, int64_t(3)), centres, 0.1).l1.item<double>(), 0.0);
  EXPECT_THROW(image_object_loss(p, labels.view({2}), centres, 0.1), Error);
}

TEST(ImageObjectHead, SplitsClassesAndCentresInMetres) {
  torch::manual_seed(0);
  ImageObjectHead head(8);
  const torch::Tensor tokens = torch::randn({3, 5, 8});
  const ImageObjectPrediction p = head->forward(tokens);
  EXPECT_EQ(p.logits.sizes(), (std::vector<int64_t>{3, 5, 4}));
  EXPECT_EQ(p.centres.sizes(), (std::vector<int64_t>{3, 5, 2}));
  const torch::Tensor raw = head->linear->forward(tokens);
  EXPECT_TRUE(torch::allclose(p.centres, raw.narrow(-1, 4, 2) * ImageObjectHeadImpl::kCentreScaleM));
}

// ---- the 2b sizes against docs/reference/sgdrive.md's estimates ----

TEST(HeadSizes, SgDrive2bMatchesTheSpecEstimates) {
  WorldModelConfig c = load_world_model_config("sgdrive-2b");
  auto start = std::chrono::steady_clock::now();
  OccupancyDecoder decoder(c.hidden, c.occupancy);
  GoalHead goal(c.hidden, c.goal);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // §6.1: ≈ 33.6 M per occupancy decoder; §6.3: 16 hidden linears, ≈ 37.8 M [E].
  EXPECT_NEAR(parameter_count(*decoder) / 1e6, 33.6, 0.05);
  EXPECT_NEAR(parameter_count(*goal) / 1e6, 37.8, 0.05);
  int linears = 0;
  for (const auto& m : goal->modules()) linears += m->as<torch::nn::Linear>() != nullptr;
  EXPECT_EQ(linears, 17);
  std::printf("2b occupancy decoder + goal MLP constructed in %.2f s\n", seconds);
}

// ---- all heads, the §7 world loss ----

TEST(WorldHeads, TinyForwardLossAndBackward) {
  WorldModelConfig c = tiny();
  c.loss_weights.agent = 0.5;
  c.loss_weights.agent_future = 0.25;
  torch::manual_seed(2);
  WorldHeads heads(c);
  const int64_t B = 2, Q = c.queries.world_tokens() + c.queries.dream_tokens();
  torch::Tensor hidden = torch::randn({B, Q + 3, c.hidden}, torch::requires_grad());
  torch::Tensor positions = torch::arange(3, Q + 3).repeat({B, 1});
  WorldPredictions p = heads->forward(gather_query_states(hidden, positions, c.queries));
  WorldTargets t;
  const auto& o = c.occupancy;
  t.occ = (torch::rand({B, o.out_x, o.out_y, o.out_z}) < 0.05).to(torch::kLong);
  t.occ_future = torch::zeros({B, o.out_x, o.out_y, o.out_z}, torch::kLong);  // all free: the guard
  t.agent = {truth({0, 2}, {{5, 1, 0, 4, 2, 1.5, 0}, {12, -3, 0, 1.8, 0.6, 1.6, 1}}), truth({}, {})};
  t.agent_future = {truth({}, {}), truth({1}, {{8, 0, 0, 0.6, 0.6, 1.7, 0}})};
  t.goal = torch::tensor({20.0f, 1.0f, 15.0f, -2.0f}).view({2, 2});
  auto gen = generator(4);
  WorldLoss loss = heads->loss(p, t, gen);
  const double expected = loss.occ.total.item<double>() + loss.occ_future.total.item<double>() +
                          0.5 * loss.agent.total.item<double>() + 0.25 * loss.agent_future.total.item<double>() +
                          loss.goal.item<double>();
  EXPECT_NEAR(loss.total.item<double>(), expected, 1e-4);
  EXPECT_EQ(loss.occ_future.bce.item<double>(), 0.0);
  loss.total.backward();
  EXPECT_GT(hidden.grad().abs().sum().item<double>(), 0);
  EXPECT_EQ(hidden.grad().narrow(1, 0, 3).abs().sum().item<double>(), 0);  // not a query slot
}

TEST(WorldHeads, DisabledGroupsHaveNoHead) {
  WorldModelConfig c = tiny();
  c.queries.dream_world = false;
  c.queries.goal = 0;
  WorldHeads heads(c);
  EXPECT_TRUE(heads->occ && heads->agent);
  EXPECT_FALSE(heads->goal || heads->occ_future || heads->agent_future);
}

}  // namespace
}  // namespace sgdrive::world_model
