#include "model/vlm/qwen2.h"

#include "common/error.h"

namespace sgdrive::vlm {

namespace {

// t [B|1, X, L, Y] (a mask or a RoPE table) at the rows [B, K] of its dim 2 → [B, X, K, Y].
torch::Tensor rows_of(const torch::Tensor& t, const torch::Tensor& rows) {
  const int64_t B = rows.size(0), K = rows.size(1);
  return t.expand({B, t.size(1), t.size(2), t.size(3)})
      .gather(2, rows.view({B, 1, K, 1}).expand({B, t.size(1), K, t.size(3)}));
}

}  // namespace

Qwen2RmsNormImpl::Qwen2RmsNormImpl(int64_t width, double eps) : eps_(eps) {
  weight = register_parameter("weight", torch::ones({width}));
}

torch::Tensor Qwen2RmsNormImpl::forward(const torch::Tensor& x) {
  torch::Tensor xf = x.to(torch::kFloat);
  torch::Tensor normalised = xf * torch::rsqrt(xf.pow(2).mean(-1, true) + eps_);
  return weight * normalised.to(x.scalar_type());
}

Qwen2AttentionImpl::Qwen2AttentionImpl(const LlmConfig& c)
    : heads_(c.heads), kv_heads_(c.kv_heads), head_dim_(c.head_dim) {
  const int64_t q = heads_ * head_dim_, kv = kv_heads_ * head_dim_;
  q_proj = register_module("q_proj", torch::nn::Linear(c.hidden, q));
  k_proj = register_module("k_proj", torch::nn::Linear(c.hidden, kv));
  v_proj = register_module("v_proj", torch::nn::Linear(c.hidden, kv));
  o_proj = register_module("o_proj", torch::nn::Linear(torch::nn::LinearOptions(q, c.hidden).bias(false)));
}

torch::Tensor Qwen2AttentionImpl::forward(const torch::Tensor& x, const DecoderInputs& in, torch::Tensor* cache_keys,
                                          torch::Tensor* cache_values, const torch::Tensor& rows) {
  const int64_t B = x.size(0);
  // Head h is rows h·D .. h·D+D-1 of each projection (§5.4).
  auto heads = [&](const torch::Tensor& t, int64_t n) { return t.view({B, t.size(1), n, head_dim_}).transpose(1, 2); };
  const bool some = rows.defined();
  const RopeTables q_rope = some ? RopeTables{rows_of(in.rope.cos, rows), rows_of(in.rope.sin, rows)} : in.rope;
  const torch::Tensor mask = some && in.mask.defined() ? rows_of(in.mask, rows) : in.mask;
  torch::Tensor q = apply_rope(heads(q_proj(some ? gather_positions(x, rows) : x), heads_), q_rope);
  torch::Tensor k = apply_rope(heads(k_proj(x), kv_heads_), in.rope);
  torch::Tensor v = heads(v_proj(x), kv_heads_);
  if (cache_keys) {
    if (cache_keys->defined()) {
      k = torch::cat({*cache_keys, k}, 2);
      v = torch::cat({*cache_values, v}, 2);
    }
    *cache_keys = k;
    *cache_values = v;
  }
  torch::Tensor o = attention(q, k, v, mask);  // [B, heads, L or K, D]
  return o_proj(o.transpose(1, 2).reshape({B, q.size(2), heads_ * head_dim_}));
}

Qwen2MlpImpl::Qwen2MlpImpl(const LlmConfig& c) {
  auto no_bias = [](int64_t in, int64_t out) { return torch::nn::LinearOptions(in, out).bias(false); };
  gate_proj = register_module("gate_proj", torch::nn::Linear(no_bias(c.hidden, c.intermediate)));
  up_proj = register_module("up_proj", torch::nn::Linear(no_bias(c.hidden, c.intermediate)));
  down_proj = register_module("down_proj", torch::nn::Linear(no_bias(c.intermediate, c.hidden)));
}

torch::Tensor Qwen2MlpImpl::forward(const torch::Tensor& x) {
  return down_proj(torch::silu(gate_proj(x)) * up_proj(x));
}

Qwen2DecoderLayerImpl::Qwen2DecoderLayerImpl(const LlmConfig& c) {
  self_attn = register_module("self_attn", Qwen2Attention(c));
  mlp = register_module("mlp", Qwen2Mlp(c));
  input_layernorm = register_module("input_layernorm", Qwen2RmsNorm(c.hidden, c.rms_eps));
  post_attention_layernorm = register_module("post_attention_layernorm", Qwen2RmsNorm(c.hidden, c.rms_eps));
}

torch::Tensor Qwen2DecoderLayerImpl::forward(const torch::Tensor& x, const DecoderInputs& in, torch::Tensor* cache_keys,
                                             torch::Tensor* cache_values, const torch::Tensor& rows) {
  const torch::Tensor residual = rows.defined() ? gather_positions(x, rows) : x;
  torch::Tensor h = residual + self_attn->forward(input_layernorm(x), in, cache_keys, cache_values, rows);
  return h + mlp(post_attention_layernorm(h));
}

Qwen2ModelImpl::Qwen2ModelImpl(const LlmConfig& c) : config_(c) {
  embed_tokens = register_module("embed_tokens", torch::nn::Embedding(c.vocab_size, c.hidden));
  layers = register_module("layers", torch::nn::ModuleList());
  for (int i = 0; i < c.layers; ++i) layers->push_back(Qwen2DecoderLayer(c));
  norm = register_module("norm", Qwen2RmsNorm(c.hidden, c.rms_eps));
}

torch::Tensor Qwen2ModelImpl::forward(const torch::Tensor& embeddings, const torch::Tensor& mask,
                                      const torch::Tensor& positions, KvCache* cache, const torch::Tensor& rows) {
  require(embeddings.dim() == 3 && embeddings.size(2) == config_.hidden,
          "decoder input must be [batch, length, {}], got {}-D", config_.hidden, embeddings.dim());
  const int64_t B = embeddings.size(0), L = embeddings.size(1), past = cache ? cache->length() : 0;
  const auto device = embeddings.device();
  torch::Tensor pos = positions.defined()
                          ? positions.to(device, torch::kLong).expand({B, L})
                          : torch::arange(past, past + L, torch::TensorOptions(torch::kLong).device(device)).expand({B, L});
  const int64_t last = pos.numel() ? pos.max().item<int64_t>() : 0;
  require(last < config_.max_positions && (pos.numel() == 0 || pos.min().item<int64_t>() >= 0),
          "positions must lie in [0, {}) (llm.max_positions), got up to {}", config_.max_positions, last);

  DecoderInputs in;
  in.rope = rope_tables(pos, config_.head_dim, config_.rope_theta);
  // One new token after a cache may see everything: no mask needed.
  if (mask.defined()) in.mask = mask;
  else if (L > 1) in.mask = causal_mask(L, past, torch::TensorOptions(torch::kFloat).device(device));

  if (cache && cache->keys.empty()) {
    cache->keys.resize(layers->size());
    cache->values.resize(layers->size());
  }
  const torch::Tensor kept = rows.defined() ? rows.to(device, torch::kLong) : torch::Tensor();
  if (kept.defined())
    require(kept.dim() == 2 && kept.size(0) == B &&
                (kept.numel() == 0 || (kept.min().item<int64_t>() >= 0 && kept.max().item<int64_t>() < L)),
            "decoder rows must be [batch {}, K] in [0, {})", B, L);
  torch::Tensor x = embeddings;
  for (size_t i = 0; i < layers->size(); ++i)
    x = layers[i]->as<Qwen2DecoderLayer>()->forward(x, in, cache ? &cache->keys[i] : nullptr,
                                                    cache ? &cache->values[i] : nullptr,
                                                    i + 1 == layers->size() ? kept : torch::Tensor());
  return norm(x);
}

Qwen2ForCausalLmImpl::Qwen2ForCausalLmImpl(const LlmConfig& c) {
  model = register_module("model", Qwen2Model(c));
  lm_head = register_module("lm_head", torch::nn::Linear(torch::nn::LinearOptions(c.hidden, c.vocab_size).bias(false)));
}

torch::Tensor gather_positions(const torch::Tensor& hidden, const torch::Tensor& positions) {
  require(positions.dim() == 2 && positions.size(0) == hidden.size(0), "positions must be [batch {}, K]",
          hidden.size(0));
  torch::Tensor index = positions.to(hidden.device(), torch::kLong);
  require(index.numel() == 0 || (index.min().item<int64_t>() >= 0 && index.max().item<int64_t>() < hidden.size(1)),
          "positions must lie in [0, {})", hidden.size(1));
  return hidden.gather(1, index.unsqueeze(-1).expand({-1, -1, hidden.size(2)}));
}

}  // namespace sgdrive::vlm
