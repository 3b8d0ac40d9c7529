// The Qwen2 decoder and InternVL's forward paths against naive recomputations (docs/reference/internvl3.md §3–§4,
// docs/reference/sgdrive.md §5.2).
#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "model/vlm/attention.h"
#include "model/vlm/internvl.h"

using namespace sgdrive::vlm;

namespace {

constexpr int kImageContext = 63;

VlmConfig small_config() {
  VlmConfig c;
  c.vision = {56, 14, 16, 1, 2, 32, 1e-6};  // 4×4 patches → 4 tokens per tile
  c.llm = {32, 2, 4, 2, 8, 48, 1e-6, 1e4, 64, 512};
  return c;
}

// Weights large enough that attention is far from uniform and every term matters.
void randomize(torch::nn::Module& module, uint64_t seed) {
  torch::NoGradGuard no_grad;
  auto generator = at::make_generator<at::CPUGeneratorImpl>(seed);
  for (auto& p : module.named_parameters()) {
    torch::Tensor noise = torch::empty(p.value().sizes()).normal_(0, 0.3, generator);
    bool norm_weight = p.value().dim() == 1 && p.key().find("norm") != std::string::npos;
    p.value().copy_(norm_weight ? 1 + noise : noise);
  }
}

InternVL small_model(uint64_t seed = 11) {
  InternVL model(small_config());
  randomize(*model, seed);
  return model;
}

torch::Tensor random_embeddings(int64_t batch, int64_t length, uint64_t seed) {
  auto generator = at::make_generator<at::CPUGeneratorImpl>(seed);
  return torch::empty({batch, length, 32}).normal_(0, 1, generator);
}

torch::Tensor rms(const torch::Tensor& x, const torch::Tensor& w, double eps) {
  return x / torch::sqrt(x.pow(2).mean(-1, true) + eps) * w;
}

// §3 written out in double precision for one sequence x [L, hidden], causal, positions 0..L-1.
torch::Tensor naive_decoder(Qwen2Model& m, const LlmConfig& c, torch::Tensor x) {
  x = x.to(torch::kDouble);
  const int64_t L = x.size(0), D = c.head_dim, group = c.heads / c.kv_heads;
  auto d = [](const torch::Tensor& t) { return t.detach().to(torch::kDouble); };
  auto rotate = [&](torch::Tensor t) {  // t [L, D]: rotate pair (i, i + D/2) by p · θ^(-2i/D)
    torch::Tensor out = t.clone();
    for (int64_t p = 0; p < L; ++p)
      for (int64_t i = 0; i < D / 2; ++i) {
        double angle = p * std::pow(c.rope_theta, -2.0 * i / D);
        double a = t[p][i].item<double>(), b = t[p][i + D / 2].item<double>();
        out[p][i] = a * std::cos(angle) - b * std::sin(angle);
        out[p][i + D / 2] = b * std::cos(angle) + a * std::sin(angle);
      }
    return out;
  };
  for (const auto& module : *m->layers) {
    auto layer = module->as<Qwen2DecoderLayer>();
    auto& at = layer->self_attn;
    torch::Tensor a = rms(x, d(layer->input_layernorm->weight), c.rms_eps);
    torch::Tensor q = a.matmul(d(at->q_proj->weight).t()) + d(at->q_proj->bias);
    torch::Tensor k = a.matmul(d(at->k_proj->weight).t()) + d(at->k_proj->bias);
    torch::Tensor v = a.matmul(d(at->v_proj->weight).t()) + d(at->v_proj->bias);
    std::vector<torch::Tensor> heads;
    for (int64_t h = 0; h < c.heads; ++h) {
      int64_t g = h / group;
      torch::Tensor qh = rotate(q.narrow(1, h * D, D)), kh = rotate(k.narrow(1, g * D, D));
      torch::Tensor s = qh.matmul(kh.t()) / std::sqrt(double(D));
      for (int64_t i = 0; i < L; ++i)
        for (int64_t j = i + 1; j < L; ++j) s[i][j] = -INFINITY;
      heads.push_back(torch::softmax(s, -1).matmul(v.narrow(1, g * D, D)));
    }
    x = x + torch::cat(heads, 1).matmul(d(at->o_proj->weight).t());
    torch::Tensor n = rms(x, d(layer->post_attention_layernorm->weight), c.rms_eps);
    auto& mlp = layer->mlp;
    torch::Tensor gate = n.matmul(d(mlp->gate_proj->weight).t());
    torch::Tensor up = n.matmul(d(mlp->up_proj->weight).t());
    x = x + (gate * torch::sigmoid(gate) * up).matmul(d(mlp->down_proj->weight).t());
  }
  return rms(x, d(m->norm->weight), c.rms_eps);
}

}  // namespace

TEST(Decoder, CausalPrefillMatchesNaiveRecomputation) {
  InternVL model = small_model();
  torch::NoGradGuard no_grad;
  torch::Tensor x = random_embeddings(1, 7, 1);
  torch::Tensor got = model->prefill(x);
  torch::Tensor expected = naive_decoder(model->language_model->model, model->config().llm, x[0]);
  EXPECT_TRUE(torch::allclose(got[0].to(torch::kDouble), expected, 1e-4, 1e-4))
      << (got[0].to(torch::kDouble) - expected).abs().max().item<double>();
  // Causality: the state at position i depends on tokens 0..i only.
  for (int64_t i : {0, 3, 5}) {
    torch::Tensor prefix = model->prefill(x.narrow(1, 0, i + 1));
    EXPECT_TRUE(torch::allclose(prefix[0][i], got[0][i], 1e-5, 1e-5)) << i;
  }
}

TEST(Decoder, ChunkedPrefillWithCacheEqualsOnePass) {
  InternVL model = small_model();
  torch::NoGradGuard no_grad;
  torch::Tensor x = random_embeddings(2, 9, 2);
  torch::Tensor whole = model->prefill(x);
  KvCache cache;
  torch::Tensor first = model->prefill(x.narrow(1, 0, 4), {}, {}, &cache);
  torch::Tensor second = model->prefill(x.narrow(1, 4, 5), {}, {}, &cache);
  EXPECT_EQ(cache.length(), 9);
  EXPECT_TRUE(torch::allclose(torch::cat({first, second}, 1), whole, 1e-5, 1e-5));
}

TEST(Decoder, RowsAskedForEqualTheFullPrefillsRows) {
  InternVL model = small_model();
  torch::NoGradGuard no_grad;
  torch::Tensor x = random_embeddings(2, 9, 5);
  torch::Tensor mask = causal_mask(9, 0, torch::kFloat).clone();
  mask[0][0][7][2] = -INFINITY;  // a structured-style block, so the mask's rows must follow the rows asked for
  const torch::Tensor rows = torch::tensor({8, 2, 7, 5, 0, 7}).view({2, 3});
  KvCache full_cache, rows_cache;
  const torch::Tensor whole = model->prefill(x, mask, {}, &full_cache);
  const torch::Tensor some = model->prefill(x, mask, {}, &rows_cache, rows);
  ASSERT_EQ(some.sizes().vec(), (std::vector<int64_t>{2, 3, 32}));
  EXPECT_TRUE(torch::allclose(some, gather_positions(whole, rows), 1e-5, 1e-5));
  // The cache still holds every row's keys and values in every layer.
  EXPECT_EQ(rows_cache.length(), 9);
  for (size_t i = 0; i < full_cache.keys.size(); ++i) {
    EXPECT_TRUE(torch::allclose(rows_cache.keys[i], full_cache.keys[i], 1e-5, 1e-5)) << i;
    EXPECT_TRUE(torch::allclose(rows_cache.values[i], full_cache.values[i], 1e-5, 1e-5)) << i;
  }
  EXPECT_THROW(model->prefill(x, mask, {}, nullptr, torch::tensor({9, 0}).view({2, 1})), sgdrive::Error);
  EXPECT_THROW(model->prefill(x, mask, {}, nullptr, torch::tensor({1, 2, 3})), sgdrive::Error);
}

TEST(Decoder, BlockedPositionHasNoInfluence) {
  InternVL model = small_model();
  torch::NoGradGuard no_grad;
  const int64_t L = 6, blocked = 2;
  torch::Tensor x = random_embeddings(1, L, 3);
  torch::Tensor perturbed = x.clone();
  perturbed[0][blocked] += 5.0;

  // Structured-style mask: causal, but no other token may read position 2 (docs/reference/sgdrive.md §5.1b).
  torch::Tensor mask = causal_mask(L, 0, torch::kFloat).clone();
  for (int64_t i = 0; i < L; ++i)
    if (i != blocked) mask[0][0][i][blocked] = -INFINITY;
  torch::Tensor a = model->prefill(x, mask), b = model->prefill(perturbed, mask);
  for (int64_t i = 0; i < L; ++i) {
    if (i == blocked) EXPECT_FALSE(torch::allclose(a[0][i], b[0][i])) << "the blocked token sees itself";
    else EXPECT_TRUE(torch::allclose(a[0][i], b[0][i], 1e-6, 1e-6)) << i;
  }
  // Without the block, later tokens do change: the check above can fail.
  torch::Tensor c = model->prefill(x), e = model->prefill(perturbed);
  EXPECT_FALSE(torch::allclose(c[0][L - 1], e[0][L - 1], 1e-3, 1e-3));
  // A mask of the wrong shape is a clear error.
  EXPECT_THROW(model->prefill(x, torch::zeros({1, 1, L, L + 1})), sgdrive::Error);
}

TEST(Decoder, PerHeadAndPerSampleMasksBroadcast) {
  InternVL model = small_model();
  torch::NoGradGuard no_grad;
  torch::Tensor x = random_embeddings(2, 5, 4);
  torch::Tensor causal = causal_mask(5, 0, torch::kFloat);
  torch::Tensor expanded = causal.expand({2, 4, 5, 5}).contiguous();
  EXPECT_TRUE(torch::allclose(model->prefill(x, expanded), model->prefill(x), 1e-6, 1e-6));
}

TEST(InternVL, ImageRowsFillTheContextSlotsInOrder) {
  InternVL model = small_model();
  torch::NoGradGuard no_grad;
  torch::Tensor ids = torch::tensor({5, kImageContext, kImageContext, 7, kImageContext, kImageContext}).unsqueeze(0);
  torch::Tensor images = torch::arange(4 * 32, torch::kFloat).view({1, 4, 32});
  torch::Tensor x = model->embed(ids, images, kImageContext);
  torch::Tensor table = model->language_model->model->embed_tokens->weight;
  EXPECT_TRUE(torch::equal(x[0][0], table[5]));
  EXPECT_TRUE(torch::equal(x[0][3], table[7]));
  const int64_t slots[4] = {1, 2, 4, 5};
  for (int r = 0; r < 4; ++r) EXPECT_TRUE(torch::equal(x[0][slots[r]], images[0][r])) << r;
  EXPECT_THROW(model->embed(ids, images.narrow(1, 0, 3), kImageContext), sgdrive::Error);  // 4 slots, 3 rows
  EXPECT_THROW(model->embed(ids, {}, kImageContext), sgdrive::Error);
  EXPECT_THROW(model->embed(torch::tensor({64}).unsqueeze(0), {}, kImageContext), sgdrive::Error);  // vocab 64
}

TEST(InternVL, GatherPicksTheRequestedPositions) {
  torch::Tensor hidden = torch::arange(2 * 5 * 3, torch::kFloat).view({2, 5, 3});
  torch::Tensor got = gather_positions(hidden, torch::tensor({1, 4, 0, 2}).view({2, 2}));
  EXPECT_TRUE(torch::equal(got[0][1], hidden[0][4]));
  EXPECT_TRUE(torch::equal(got[1][0], hidden[1][0]));
  EXPECT_TRUE(torch::equal(got[1][1], hidden[1][2]));
  EXPECT_THROW(gather_positions(hidden, torch::tensor({5, 0, 0, 0}).view({2, 2})), sgdrive::Error);
}

TEST(InternVL, CachedGenerationEqualsFullRecomputationEveryStep) {
  InternVL model = small_model();
  torch::Tensor pixels = torch::randn({2, 3, 56, 56});
  GenerationRequest request;
  std::vector<int64_t> ids = {1, 2};
  ids.insert(ids.end(), 8, kImageContext);  // 2 tiles × 4 tokens
  ids.push_back(3);
  request.input_ids = torch::tensor(ids);
  request.pixel_values = pixels;
  request.image_context_id = kImageContext;
  request.max_new_tokens = 6;
  GenerationResult result = model->generate_greedy(request);
  ASSERT_EQ(result.tokens.size(), 6u);

  torch::NoGradGuard no_grad;
  torch::Tensor images = model->encode_images(pixels);
  for (size_t step = 0; step < result.tokens.size(); ++step) {
    torch::Tensor x = model->embed(torch::tensor(ids).unsqueeze(0), images, kImageContext);
    torch::Tensor logits = model->logits(model->prefill(x))[0][-1];
    EXPECT_TRUE(torch::allclose(result.logits[step], logits, 1e-4, 1e-4)) << step;
    EXPECT_EQ(result.tokens[step], logits.argmax().item<int64_t>()) << step;
    ids.push_back(result.tokens[step]);
  }
  // A stop id ends generation right after it is produced.
  request.stop_ids = {result.tokens[2]};
  std::vector<int64_t> stopped = model->generate_greedy(request).tokens;
  EXPECT_EQ(stopped.back(), result.tokens[2]);
  EXPECT_LE(stopped.size(), 3u);
}

TEST(InternVL, TinyPresetEncodesTilesIntoTokensPerTile) {
  VlmConfig config = load_vlm_config("tiny");
  InternVL model(config);
  init_weights(*model, 1);
  torch::NoGradGuard no_grad;
  torch::Tensor out = model->encode_images(torch::randn({2, 3, 224, 224}));
  EXPECT_EQ(out.sizes().vec(), (std::vector<int64_t>{2, 64, config.llm.hidden}));
}

TEST(InternVL, Bfloat16FollowsFloat32) {
  InternVL model = small_model();
  torch::NoGradGuard no_grad;
  torch::Tensor pixels = torch::randn({1, 3, 56, 56});
  torch::Tensor x = random_embeddings(1, 6, 5);
  torch::Tensor images32 = model->encode_images(pixels), hidden32 = model->prefill(x);
  model->to(torch::kBFloat16);
  torch::Tensor images16 = model->encode_images(pixels), hidden16 = model->prefill(x.to(torch::kBFloat16));
  EXPECT_EQ(hidden16.scalar_type(), torch::kBFloat16);
  EXPECT_TRUE(torch::allclose(images16.to(torch::kFloat), images32, 0.05, 0.1));
  EXPECT_TRUE(torch::allclose(hidden16.to(torch::kFloat), hidden32, 0.05, 0.1));
}

TEST(InternVL, InitialisationDependsOnTheSeedOnly) {
  InternVL a(small_config()), b(small_config()), c(small_config());
  init_weights(*a, 3);
  init_weights(*b, 3);
  init_weights(*c, 4);
  auto pa = a->named_parameters(), pb = b->named_parameters(), pc = c->named_parameters();
  for (const auto& p : pa) EXPECT_TRUE(torch::equal(p.value(), pb[p.key()])) << p.key();
  EXPECT_FALSE(torch::equal(pa["mlp1.1.weight"], pc["mlp1.1.weight"]));
  EXPECT_EQ(pa["vision_model.encoder.layers.0.ls1"][0].item<float>(), 0.1f);
  EXPECT_EQ(pa["language_model.model.norm.weight"][0].item<float>(), 1.0f);
  EXPECT_EQ(pa["mlp1.1.bias"].abs().sum().item<float>(), 0.0f);
  EXPECT_NEAR(pa["language_model.model.embed_tokens.weight"].std().item<float>(), 0.02, 0.002);
}
