// The structured mask of docs/reference/sgdrive.md §5, by its exact pattern and by behaviour: through a small
// random attention stack, perturbing one query group's inputs must leave every group that may not
// see it unchanged under `structured` and change them under `causal`.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <map>
#include <set>
#include <string>

#include "common/error.h"
#include "model/vlm/qwen2.h"
#include "model/world_model/structured_mask.h"

namespace sgdrive::world_model {
namespace {

using G = QueryGroup;

// P (prefix) | O O | A | G | D (delimiter) | Of Of | Af | T (answer): N = 10.
QueryLayout small_layout() {
  QueryLayout l;
  l[G::kOcc] = {1, 3};
  l[G::kAgent] = {3, 4};
  l[G::kGoal] = {4, 5};
  l[G::kOccFuture] = {6, 8};
  l[G::kAgentFuture] = {8, 9};
  return l;
}

std::vector<std::string> pattern(const torch::Tensor& allow) {
  std::vector<std::string> rows;
  for (int64_t i = 0; i < allow.size(0); ++i) {
    std::string row;
    for (int64_t j = 0; j < allow.size(1); ++j) row += allow[i][j].item<bool>() ? '1' : '0';
    rows.push_back(row);
  }
  return rows;
}

TEST(StructuredMask, ExactPatternOfTheSection51Table) {
  // Written by hand from the §5.1 table, columns P O O A G D Of Of Af T.
  const std::vector<std::string> expected = {
      "1000000000",  // P: causal
      "1110000000",  // O: prefix, its own block both ways
      "1110000000",
      "1001000000",  // A: prefix, not O, itself
      "1000100000",  // G: prefix, not O / A, itself
      "1111110000",  // delimiter: plain causal
      "1110011100",  // Of: prefix, O (same category), not A / G, the delimiter, itself
      "1110011100",
      "1001010010",  // Af: prefix, A (same category), not O / G / Of, the delimiter, itself
      "1111111111",  // answer: plain causal
  };
  MaskConfig config;
  EXPECT_EQ(pattern(allowed_attention(small_layout(), 10, config)), expected);

  config.block_delimiters = true;  // the future groups lose the delimiter column
  std::vector<std::string> blocked = expected;
  for (int r : {6, 7, 8}) blocked[r][5] = '0';
  EXPECT_EQ(pattern(allowed_attention(small_layout(), 10, config)), blocked);

  config.mode = MaskMode::kCausal;
  const std::vector<std::string> causal = pattern(allowed_attention(small_layout(), 10, config));
  for (int i = 0; i < 10; ++i) EXPECT_EQ(causal[i], std::string(i + 1, '1') + std::string(9 - i, '0'));
}

TEST(StructuredMask, AdditiveBiasIsFiniteAndAndsPadding) {
  MaskConfig config;
  torch::Tensor valid = torch::ones({2, 10}, torch::kBool);
  valid[1][0] = false;  // sample 1: its first key is padding
  torch::Tensor bias = attention_bias({small_layout(), small_layout()}, valid, config);
  ASSERT_EQ(bias.sizes(), (std::vector<int64_t>{2, 1, 10, 10}));
  EXPECT_TRUE(torch::isfinite(bias).all().item<bool>());
  const float lowest = std::numeric_limits<float>::lowest();
  EXPECT_EQ(bias[0][0][3][0].item<float>(), 0.0f);     // A sees the prefix
  EXPECT_EQ(bias[0][0][3][1].item<float>(), lowest);   // but not O
  EXPECT_EQ(bias[1][0][3][0].item<float>(), lowest);   // padding key blocked for everyone
  EXPECT_EQ(bias[1][0][9][0].item<float>(), lowest);
  EXPECT_EQ(bias[1][0][9][9].item<float>(), 0.0f);
  // The padding row itself is fully blocked; softmax over it stays finite (no NaN).
  EXPECT_TRUE(torch::isfinite(torch::softmax(bias[1][0][0], 0)).all().item<bool>());
}

TEST(StructuredMask, LayoutFromTokenIds) {
  const int64_t world = 100, dream = 101;
  // pad pad P <world> W×4 </world> <dream> D×3 </dream> T
  std::vector<int64_t> ids = {0, 0, 7, 50, world, world, world, world, 51, 52, dream, dream, dream, 53, 9};
  QueryCounts counts{2, 1, 1, true};  // occ 2, agent 1, goal 1
  QueryLayout l = find_query_layout(ids, world, dream, counts);
  EXPECT_EQ(l[G::kOcc].begin, 4);
  EXPECT_EQ(l[G::kOcc].end, 6);
  EXPECT_EQ(l[G::kAgent].begin, 6);
  EXPECT_EQ(l[G::kGoal].begin, 7);
  EXPECT_EQ(l[G::kGoal].end, 8);
  EXPECT_EQ(l[G::kOccFuture].begin, 10);
  EXPECT_EQ(l[G::kOccFuture].end, 12);
  EXPECT_EQ(l[G::kAgentFuture].begin, 12);
  EXPECT_EQ(l[G::kAgentFuture].end, 13);
  counts.occ = 3;
  EXPECT_THROW(find_query_layout(ids, world, dream, counts), Error);  // 4 world tokens, 5 expected
  ids[5] = 7;
  counts.occ = 1;
  EXPECT_THROW(find_query_layout(ids, world, dream, counts), Error);  // not contiguous
}

// A small random transformer (no norms): x ← x + attn(x; bias), x ← x + tanh(x W1) W2, in double
// so unchanged outputs are unchanged to the last bits.
struct TinyStack {
  int64_t d = 16;
  std::vector<std::array<torch::Tensor, 6>> layers;
  TinyStack(int n_layers) {
    torch::manual_seed(3);
    for (int i = 0; i < n_layers; ++i) {
      std::array<torch::Tensor, 6> w;
      for (auto& t : w) t = torch::randn({d, d}, torch::kFloat64) / std::sqrt(static_cast<double>(d));
      layers.push_back(w);
    }
  }
  torch::Tensor forward(torch::Tensor x, const torch::Tensor& bias) const {
    for (const auto& w : layers) {
      torch::Tensor scores = torch::matmul(x.matmul(w[0]), x.matmul(w[1]).transpose(1, 2)) / std::sqrt(double(d));
      torch::Tensor attn = torch::softmax(scores + bias.squeeze(1), 2);
      x = x + torch::matmul(attn, x.matmul(w[2])).matmul(w[3]);
      x = x + torch::tanh(x.matmul(w[4])).matmul(w[5]);
    }
    return x;
  }
};

// Two samples of 22 tokens; sample 1 is left-padded by 2.
// prefix | O×4 | A×2 | G | D×2 | Of×4 | Af×2 | T×2
struct Batch {
  std::vector<QueryLayout> layouts;
  torch::Tensor valid;
  std::vector<int64_t> prefix_begin;
};
Batch make_batch() {
  const int64_t world = 100, dream = 101;
  QueryCounts counts{4, 2, 1, true};
  Batch b;
  b.valid = torch::ones({2, 22}, torch::kBool);
  for (int64_t pad : {0, 2}) {
    std::vector<int64_t> ids(pad, 0);
    for (int i = 0; i < 5 - pad; ++i) ids.push_back(1 + i);
    for (int i = 0; i < 7; ++i) ids.push_back(world);
    ids.insert(ids.end(), {50, 51});
    for (int i = 0; i < 6; ++i) ids.push_back(dream);
    ids.insert(ids.end(), {60, 61});
    b.layouts.push_back(find_query_layout(ids, world, dream, counts));
    b.prefix_begin.push_back(pad);
    for (int64_t i = 0; i < pad; ++i) b.valid[1][i] = false;
  }
  return b;
}

// Which groups each group may see, transitively (§5.1 with the delimiters blocked).
const std::map<G, std::set<G>> kSees = {
    {G::kOcc, {G::kOcc}},
    {G::kAgent, {G::kAgent}},
    {G::kGoal, {G::kGoal}},
    {G::kOccFuture, {G::kOcc, G::kOccFuture}},
    {G::kAgentFuture, {G::kAgent, G::kAgentFuture}},
};

// Max |Δ output| over group `watch` of every sample when the inputs of group `perturbed` change.
double response(const TinyStack& net, const Batch& b, const MaskConfig& config, G perturbed, G watch) {
  torch::manual_seed(11);
  torch::Tensor x = torch::randn({2, 22, net.d}, torch::kFloat64);
  torch::Tensor bias = attention_bias(b.layouts, b.valid, config, torch::kFloat64);
  torch::Tensor y = x.clone();
  double change = 0;
  for (int s = 0; s < 2; ++s) {
    const Span p = b.layouts[s][perturbed];
    y[s].slice(0, p.begin, p.end) += torch::randn({p.size(), net.d}, torch::kFloat64);
  }
  torch::Tensor a = net.forward(x, bias), c = net.forward(y, bias);
  for (int s = 0; s < 2; ++s) {
    const Span w = b.layouts[s][watch];
    change = std::max(change, (a[s].slice(0, w.begin, w.end) - c[s].slice(0, w.begin, w.end)).abs().max().item<double>());
  }
  return change;
}

TEST(StructuredMask, BlockedGroupsNeverSeeAPerturbationThroughTwoLayers) {
  TinyStack net(2);
  Batch b = make_batch();
  MaskConfig structured;
  structured.block_delimiters = true;  // closes the one-hop delimiter path (§5.1 subtleties)
  MaskConfig causal;
  causal.mode = MaskMode::kCausal;
  for (G perturbed : kAllQueryGroups)
    for (G watch : kAllQueryGroups) {
      if (watch == perturbed) continue;
      const bool sees = kSees.at(watch).count(perturbed) > 0;
      const double s = response(net, b, structured, perturbed, watch);
      if (sees)
        EXPECT_GT(s, 1e-3) << query_group_name(watch) << " should see " << query_group_name(perturbed);
      else
        EXPECT_LT(s, 1e-12) << query_group_name(watch) << " must not see " << query_group_name(perturbed);
      // Causal: every later group sees it.
      if (static_cast<int>(watch) > static_cast<int>(perturbed)) {
        EXPECT_GT(response(net, b, causal, perturbed, watch), 1e-3)
            << "causal: " << query_group_name(watch) << " should see " << query_group_name(perturbed);
      }
    }
}

TEST(StructuredMask, OneLayerHonoursTheTableAndTwoLayersLeakThroughDelimiters) {
  Batch b = make_batch();
  MaskConfig code_default;  // block_delimiters = false, as the released code
  TinyStack one(1);
  for (G perturbed : kAllQueryGroups)
    for (G watch : kAllQueryGroups)
      if (watch != perturbed && !kSees.at(watch).count(perturbed)) {
        EXPECT_LT(response(one, b, code_default, perturbed, watch), 1e-12)
            << query_group_name(watch) << " / " << query_group_name(perturbed);
      }
  // §5.1: the delimiters open a one-hop path from the goal to the future scene.
  TinyStack two(2);
  EXPECT_GT(response(two, b, code_default, G::kGoal, G::kOccFuture), 1e-3);
}

TEST(StructuredMask, PrefixIsVisibleToAllAndPaddingToNone) {
  TinyStack net(2);
  Batch b = make_batch();
  for (MaskMode mode : {MaskMode::kStructured, MaskMode::kCausal}) {
    MaskConfig config;
    config.mode = mode;
    torch::Tensor bias = attention_bias(b.layouts, b.valid, config, torch::kFloat64);
    torch::manual_seed(5);
    torch::Tensor x = torch::randn({2, 22, net.d}, torch::kFloat64);
    torch::Tensor out = net.forward(x, bias);
    // Perturb the first real prefix token of each sample: every query group changes.
    torch::Tensor y = x.clone();
    for (int s = 0; s < 2; ++s) y[s][b.prefix_begin[s]] += 1.0;
    torch::Tensor moved = net.forward(y, bias);
    for (int s = 0; s < 2; ++s)
      for (const Span& g : b.layouts[s].groups)
        EXPECT_GT((out[s].slice(0, g.begin, g.end) - moved[s].slice(0, g.begin, g.end)).abs().max().item<double>(), 1e-3)
            << "sample " << s;
    // Perturb sample 1's padding: none of its real tokens changes.
    torch::Tensor z = x.clone();
    z[1].slice(0, 0, 2) += 5.0;
    torch::Tensor padded = net.forward(z, bias);
    EXPECT_LT((out[1].slice(0, 2) - padded[1].slice(0, 2)).abs().max().item<double>(), 1e-12);
  }
}

// The same rule through the project's Qwen2 decoder (random weights, 2 layers), which adds the
// [B, 1, N, N] bias to every layer's logits (§5.2).
TEST(StructuredMask, HoldsThroughTheQwen2Decoder) {
  vlm::LlmConfig llm;
  llm.hidden = 32;
  llm.layers = 2;
  llm.heads = 4;
  llm.kv_heads = 2;
  llm.head_dim = 8;
  llm.intermediate = 64;
  llm.vocab_size = 16;
  torch::manual_seed(9);
  vlm::Qwen2Model decoder(llm);
  torch::NoGradGuard no_grad;
  Batch b = make_batch();
  MaskConfig structured, causal;
  structured.block_delimiters = true;
  causal.mode = MaskMode::kCausal;
  const torch::Tensor x = torch::randn({2, 22, 32});
  for (G perturbed : kAllQueryGroups) {
    torch::Tensor y = x.clone();
    for (int s = 0; s < 2; ++s) {
      const Span p = b.layouts[s][perturbed];
      y[s].slice(0, p.begin, p.end) += torch::randn({p.size(), 32});
    }
    for (const MaskConfig& config : {structured, causal}) {
      const torch::Tensor bias = attention_bias(b.layouts, b.valid, config);
      const torch::Tensor delta = (decoder->forward(x, bias) - decoder->forward(y, bias)).abs();
      for (G watch : kAllQueryGroups) {
        if (watch == perturbed) continue;
        double change = 0;
        for (int s = 0; s < 2; ++s) {
          const Span w = b.layouts[s][watch];
          change = std::max(change, delta[s].slice(0, w.begin, w.end).max().item<double>());
        }
        const bool sees = config.mode == MaskMode::kCausal ? static_cast<int>(watch) > static_cast<int>(perturbed)
                                                           : kSees.at(watch).count(perturbed) > 0;
        if (sees) {
          EXPECT_GT(change, 1e-4) << query_group_name(watch) << " should see " << query_group_name(perturbed);
        } else if (config.mode == MaskMode::kStructured) {
          EXPECT_LT(change, 1e-6) << query_group_name(watch) << " must not see " << query_group_name(perturbed);
        }
      }
    }
  }
}

}  // namespace
}  // namespace sgdrive::world_model
