#include "model/vlm/qwen2.h"

#include "common/error.h"

namespace sgdrive::vlm {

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
                                          torch::Tensor* cache_values) {
  const int64_t B = x.size(0), L = x.size(1);
  // Head h is rows h·D .. h·D+D-1 of each projection (§5.4).
  auto heads = [&](const torch::Tensor& t, int64_t n) { return t.view({B, L, n, head_dim_}).transpose(1, 2); };
  torch::Tensor q = apply_rope(heads(q_proj(x), heads_), in.rope);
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
  torch::Tensor o = attention(q, k, v, in.mask);  // [B, heads, L, D]
  return o_proj(o.transpose(1, 2).reshape({B, L, heads_ * head_dim_}));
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

torch::Tensor Qwen2DecoderLayerImpl::forward(const torch::Tensor& x, const DecoderInputs& in,
                                             torch::Tensor* cache_keys, torch::Tensor* cache_values) {
  torch::Tensor h = x + self_attn->forward(input_layernorm(x), in, cache_keys, cache_values);
  return h + mlp(post_attention_layernorm(h));
}

Qwen2ModelImpl::Qwen2ModelImpl(const LlmConfig& c) : config_(c) {
  embed_tokens = register_module("embed_tokens", torch::nn::Embedding(c.vocab_size, c.hidden));
  layers = register_module("layers", torch::nn::ModuleList());
  for (int i = 0; i < c.layers; ++i) layers->push_back(Qwen2DecoderLayer(c));
  norm = register_module("norm", Qwen2RmsNorm(c.hidden, c.rms_eps));
}

torch::Tensor Qwen2ModelImpl::forward(const torch::Tensor& embeddings, const torch::Tensor& mask,
                                      const torch::Tensor& positions, KvCache* cache) {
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
  torch::Tensor x = embeddings;
  for (size_t i = 0; i < layers->size(); ++i)
    x = layers[i]->as<Qwen2DecoderLayer>()->forward(x, in, cache ? &cache->keys[i] : nullptr,
                                                    cache ? &cache->values[i] : nullptr);
  return norm(x);
}

Qwen2ForCausalLmImpl::Qwen2ForCausalLmImpl(const LlmConfig& c) {
  model = register_module("model", Qwen2Model(c));
  lm_head = register_module("lm_head", torch::nn::Linear(torch::nn::LinearOptions(c.hidden, c.vocab_size).bias(false)));
}

}  // namespace sgdrive::vlm
