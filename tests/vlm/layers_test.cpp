// Attention, RoPE, pixel shuffle and the vision layer against their definitions
// (docs/reference/internvl3.md §2–§3).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "model/vlm/attention.h"
#include "model/vlm/internvl.h"
#include "model/vlm/projector.h"

using namespace sgdrive::vlm;

namespace {

torch::Tensor random(std::vector<int64_t> shape, uint64_t seed) {
  auto generator = at::make_generator<at::CPUGeneratorImpl>(seed);
  return torch::empty(shape, torch::kDouble).normal_(0, 1, generator);
}

}  // namespace

TEST(Attention, MatchesNaiveLoopsWithMaskAndGroupedHeads) {
  const int64_t B = 2, H = 4, Hkv = 2, L = 3, S = 5, D = 8;
  torch::Tensor q = random({B, H, L, D}, 1), k = random({B, Hkv, S, D}, 2), v = random({B, Hkv, S, D}, 3);
  torch::Tensor mask = torch::zeros({B, 1, L, S}, torch::kDouble);
  mask[0][0][1][2] = -INFINITY;
  mask[1][0][0][4] = -INFINITY;
  mask[1][0][2][0] = -1e9;
  torch::Tensor got = attention(q, k, v, mask);

  auto qa = q.accessor<double, 4>(), ka = k.accessor<double, 4>(), va = v.accessor<double, 4>();
  auto ma = mask.accessor<double, 4>();
  for (int64_t b = 0; b < B; ++b)
    for (int64_t h = 0; h < H; ++h)
      for (int64_t i = 0; i < L; ++i) {
        const int64_t g = h / (H / Hkv);
        std::vector<double> w(S);
        double total = 0;
        for (int64_t j = 0; j < S; ++j) {
          double dot = 0;
          for (int64_t d = 0; d < D; ++d) dot += qa[b][h][i][d] * ka[b][g][j][d];
          w[j] = std::exp(dot / std::sqrt(double(D)) + ma[b][0][i][j]);
          total += w[j];
        }
        for (int64_t d = 0; d < D; ++d) {
          double out = 0;
          for (int64_t j = 0; j < S; ++j) out += w[j] / total * va[b][g][j][d];
          // Softmax runs in float32 (§3), so agreement is to float precision.
          EXPECT_NEAR(got[b][h][i][d].item<double>(), out, 1e-5) << b << h << i << d;
        }
      }
}

TEST(Attention, QueryHeadsShareKvHeadsInGroups) {
  // Every key equal → uniform attention → the output is the mean value of the KV head used.
  const int64_t H = 6, Hkv = 2, S = 4, D = 2;
  torch::Tensor q = random({1, H, 1, D}, 4);
  torch::Tensor k = torch::ones({1, Hkv, S, D}, torch::kDouble);
  torch::Tensor v = torch::zeros({1, Hkv, S, D}, torch::kDouble);
  v[0][0].fill_(10.0);
  v[0][1].fill_(20.0);
  torch::Tensor out = attention(q, k, v, torch::Tensor());
  for (int64_t h = 0; h < H; ++h) EXPECT_NEAR(out[0][h][0][0].item<double>(), h < 3 ? 10.0 : 20.0, 1e-9) << h;
}

TEST(Attention, CausalMaskAllowsThePastOnly) {
  torch::Tensor m = causal_mask(2, 3, torch::kFloat);  // 2 new tokens after 3 cached
  ASSERT_EQ(m.sizes().vec(), (std::vector<int64_t>{1, 1, 2, 5}));
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 5; ++j) EXPECT_EQ(m[0][0][i][j].item<float>(), j <= 3 + i ? 0.0f : -INFINITY) << i << j;
}

// attention() written out densely over every key, in double: the reference for the chunked form.
torch::Tensor dense_attention(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                              const torch::Tensor& mask) {
  const int64_t group = q.size(1) / k.size(1);
  torch::Tensor kk = k.repeat_interleave(group, 1), vv = v.repeat_interleave(group, 1);
  torch::Tensor scores = torch::matmul(q, kk.transpose(-1, -2)) / std::sqrt(double(q.size(3))) + mask;
  return torch::matmul(torch::softmax(scores, -1), vv);
}

TEST(Attention, ChunksScoreOnlyTheKeysTheirRowsMaySee) {
  // Causal over 600 rows: chunks of 256 rows see keys up to their last row.
  const torch::Tensor causal = causal_mask(600, 0, torch::kFloat);
  const std::vector<AttentionChunk> chunks = attention_chunks(1, 4, 600, 600, causal);
  ASSERT_EQ(chunks.size(), 3u);
  EXPECT_EQ(chunks[0].begin, 0);
  EXPECT_EQ(chunks[0].keys, 256);
  EXPECT_EQ(chunks[1].keys, 512);
  EXPECT_EQ(chunks[2].rows, 600 - 512);
  EXPECT_EQ(chunks[2].keys, 600);
  EXPECT_EQ(scored_pairs(causal, 4), 256.0 * 256 + 256.0 * 512 + 88.0 * 600);
  // Without a mask: one chunk over every key.
  const std::vector<AttentionChunk> open = attention_chunks(1, 4, 600, 600, torch::Tensor());
  ASSERT_EQ(open.size(), 1u);
  EXPECT_EQ(open[0].keys, 600);
  // A row that may see no key at all softmaxes over every key, so its chunk keeps them all.
  torch::Tensor blind = causal.clone();
  blind[0][0][3].fill_(std::numeric_limits<float>::lowest());
  EXPECT_EQ(attention_chunks(1, 4, 600, 600, blind)[0].keys, 600);
}

TEST(Attention, ChunkedEqualsDenseUnderCausalStructuredAndBlindMasks) {
  const int64_t B = 2, H = 4, Hkv = 2, L = 530, S = 530, D = 8;
  torch::Tensor q = random({B, H, L, D}, 5), k = random({B, Hkv, S, D}, 6), v = random({B, Hkv, S, D}, 7);
  const double lowest = std::numeric_limits<float>::lowest();
  torch::Tensor causal = causal_mask(L, 0, torch::kDouble);
  // Structured-style: the dtype's lowest instead of -inf, a block no later row reads, a row of the
  // second sample that sees nothing (uniform over every key, as a dense softmax gives).
  torch::Tensor structured = torch::zeros({B, 1, L, S}, torch::kDouble).masked_fill(causal.ne(0), lowest);
  structured.narrow(2, 300, L - 300).narrow(3, 200, 50).fill_(lowest);
  structured[1][0][270].fill_(lowest);
  for (const torch::Tensor& mask : {causal, structured}) {
    const torch::Tensor got = attention(q, k, v, mask), expected = dense_attention(q, k, v, mask);
    EXPECT_LT((got - expected).abs().max().item<double>(), 1e-5);
  }
}

TEST(Rope, MatchesTheFormula) {
  const int64_t D = 8;
  const double theta = 1e6;
  torch::Tensor positions = torch::tensor({0, 3, 1000}, torch::kLong).unsqueeze(0);
  torch::Tensor x = random({1, 1, 3, D}, 5).to(torch::kFloat);
  torch::Tensor got = apply_rope(x, rope_tables(positions, D, theta));
  const int64_t p[3] = {0, 3, 1000};
  for (int64_t l = 0; l < 3; ++l)
    for (int64_t i = 0; i < D / 2; ++i) {
      // Rotate the pair (x_i, x_{i+D/2}) by the angle p · θ^(-2i/D).
      double angle = p[l] * std::pow(theta, -2.0 * i / D);
      double a = x[0][0][l][i].item<double>(), b = x[0][0][l][i + D / 2].item<double>();
      EXPECT_NEAR(got[0][0][l][i].item<double>(), a * std::cos(angle) - b * std::sin(angle), 1e-4);
      EXPECT_NEAR(got[0][0][l][i + D / 2].item<double>(), b * std::cos(angle) + a * std::sin(angle), 1e-4);
    }
}

TEST(PixelShuffle, FollowsTheClosedForm) {
  const int64_t B = 2, rows = 4, columns = 6, C = 3;
  torch::Tensor f = torch::arange(B * rows * columns * C).view({B, rows, columns, C});
  torch::Tensor y = pixel_shuffle_v2(f, 2);
  ASSERT_EQ(y.sizes().vec(), (std::vector<int64_t>{B, 2 * 3, 4 * C}));
  auto value = [&](int64_t b, int64_t r, int64_t c, int64_t ch) { return ((b * rows + r) * columns + c) * C + ch; };
  for (int64_t b = 0; b < B; ++b)
    for (int64_t R = 0; R < 2; ++R)
      for (int64_t Cc = 0; Cc < 3; ++Cc)
        for (int64_t j = 0; j < 2; ++j)
          for (int64_t k = 0; k < 2; ++k)
            for (int64_t ch = 0; ch < C; ++ch)
              EXPECT_EQ(y[b][R * 3 + Cc][j * 2 * C + k * C + ch].item<int64_t>(), value(b, 2 * R + j, 2 * Cc + k, ch));
}

TEST(VisionLayer, MatchesTheSpecWithAFusedQkvSplit) {
  VisionConfig c;
  c.width = 8;
  c.heads = 2;
  c.mlp = 16;
  InternVisionEncoderLayer layer(c);
  init_weights(*layer, 7);
  for (auto& p : layer->parameters()) p.data().normal_(0, 0.3);  // non-trivial norms, biases and layer scales
  torch::Tensor x = torch::randn({1, 5, 8});
  torch::Tensor got = layer(x);

  // §2.1 written out: Q rows 0..7, K 8..15, V 16..23; head h = rows h·4 .. h·4+3 inside each block.
  auto ln = [](const torch::Tensor& t, const torch::nn::LayerNorm& n) {
    torch::Tensor mu = t.mean(-1, true), var = (t - mu).pow(2).mean(-1, true);
    return (t - mu) / torch::sqrt(var + 1e-6) * n->weight + n->bias;
  };
  torch::Tensor a = ln(x[0], layer->norm1);
  torch::Tensor W = layer->attn->qkv->weight, bias = layer->attn->qkv->bias;
  std::vector<torch::Tensor> heads;
  for (int h = 0; h < 2; ++h) {
    auto part = [&](int block) {
      return a.matmul(W.narrow(0, block * 8 + h * 4, 4).t()) + bias.narrow(0, block * 8 + h * 4, 4);
    };
    torch::Tensor q = part(0), k = part(1), v = part(2);
    heads.push_back(torch::softmax(q.matmul(k.t()) / 2.0, -1).matmul(v));  // 4^-0.5
  }
  torch::Tensor o = layer->attn->proj(torch::cat(heads, -1));
  torch::Tensor h = x[0] + layer->ls1 * o;
  torch::Tensor m = ln(h, layer->norm2);
  torch::Tensor fc1 = layer->mlp->fc1(m);
  torch::Tensor gelu = 0.5 * fc1 * (1 + torch::erf(fc1 / std::sqrt(2.0)));
  torch::Tensor expected = h + layer->ls2 * layer->mlp->fc2(gelu);
  EXPECT_TRUE(torch::allclose(got[0], expected, 1e-4, 1e-5));
}

TEST(VisionEmbeddings, PositionGridIsResampledForOtherTileSizes) {
  VisionConfig c;
  c.image_size = 56;  // 4×4 grid
  c.width = 4;
  InternVisionEmbeddings embeddings(c);
  torch::NoGradGuard no_grad;
  embeddings->patch_embedding->weight.zero_();
  embeddings->patch_embedding->bias.zero_();
  embeddings->class_embedding.fill_(5.0);
  embeddings->position_embedding.fill_(2.0);
  embeddings->position_embedding[0][0].fill_(-1.0);  // CLS slot
  // Native size: CLS + 16 patches; an 84-pixel tile (6×6 patches) gets a resampled grid, and a
  // bicubic resampling of a constant grid is the same constant.
  torch::Tensor native = embeddings(torch::zeros({1, 3, 56, 56}));
  torch::Tensor larger = embeddings(torch::zeros({1, 3, 84, 84}));
  ASSERT_EQ(native.size(1), 17);
  ASSERT_EQ(larger.size(1), 37);
  EXPECT_NEAR(larger[0][0][0].item<float>(), 4.0, 1e-6);  // class 5 + CLS position -1
  EXPECT_TRUE(torch::allclose(larger[0].narrow(0, 1, 36), torch::full({36, 4}, 2.0), 1e-5, 1e-5));
}
