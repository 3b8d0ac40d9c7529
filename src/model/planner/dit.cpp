#include "model/planner/dit.h"

#include <cmath>

#include "common/error.h"

namespace sgdrive::planner {

namespace nn = torch::nn;

namespace {

constexpr double kRmsEps = 1e-6;  // §8.3 RMSNorm

// SiLU → Linear(width → width·chunks) with zero weight and bias (adaLN-Zero, §8.3 "Init").
nn::Sequential zero_adaln(int64_t width, int64_t chunks) {
  nn::Linear linear(width, width * chunks);
  nn::init::zeros_(linear->weight);
  nn::init::zeros_(linear->bias);
  return nn::Sequential(nn::SiLU(), linear);
}

}  // namespace

torch::Tensor timestep_sinusoid(const torch::Tensor& t, int64_t channels, bool cos_first, double shift) {
  const int64_t half = channels / 2;
  const torch::Tensor index = torch::arange(half, t.options().dtype(torch::kFloat));
  const torch::Tensor freqs = torch::exp(-std::log(1e4) * index / (double(half) - shift));
  const torch::Tensor args = t.to(torch::kFloat).unsqueeze(1) * freqs.unsqueeze(0);
  return cos_first ? torch::cat({args.cos(), args.sin()}, 1) : torch::cat({args.sin(), args.cos()}, 1);
}

TimestepEmbedderImpl::TimestepEmbedderImpl(const PlannerConfig& c) : channels_(c.timestep_channels) {
  mlp = register_module("mlp", nn::Sequential(nn::Linear(c.timestep_channels, c.width), nn::SiLU(),
                                              nn::Linear(c.width, c.width)));
}

torch::Tensor TimestepEmbedderImpl::forward(const torch::Tensor& t) {
  return mlp->forward(timestep_sinusoid(t, channels_, /*cos_first=*/true, /*shift=*/1));
}

DitAttentionImpl::DitAttentionImpl(const PlannerConfig& c) : heads_(c.heads), head_dim_(c.head_dim()) {
  q = register_module("q", nn::Linear(c.width, c.width));
  k = register_module("k", nn::Linear(c.width, c.width));
  v = register_module("v", nn::Linear(c.width, c.width));
  out = register_module("out", nn::Linear(c.width, c.width));
  q_norm = register_module("q_norm", vlm::Qwen2RmsNorm(head_dim_, kRmsEps));
  k_norm = register_module("k_norm", vlm::Qwen2RmsNorm(head_dim_, kRmsEps));
}

torch::Tensor DitAttentionImpl::split_heads(const torch::Tensor& x) const {
  return x.view({x.size(0), x.size(1), heads_, head_dim_}).transpose(1, 2);
}

CrossKeysValues DitAttentionImpl::keys_values(const torch::Tensor& tokens) {
  return {k_norm(split_heads(k(tokens))), split_heads(v(tokens))};
}

torch::Tensor DitAttentionImpl::forward(const torch::Tensor& x, const vlm::RopeTables& rope,
                                        const CrossKeysValues* cross) {
  const torch::Tensor queries = vlm::apply_rope(q_norm(split_heads(q(x))), rope);
  torch::Tensor o;
  if (cross) {
    o = vlm::attention(queries, cross->keys, cross->values, {});
  } else {
    const torch::Tensor keys = vlm::apply_rope(k_norm(split_heads(k(x))), rope);
    o = vlm::attention(queries, keys, split_heads(v(x)), {});
  }
  return out(o.transpose(1, 2).reshape({x.size(0), x.size(1), heads_ * head_dim_}));
}

SwiGluImpl::SwiGluImpl(int64_t width) {
  w12 = register_module("w12", nn::Linear(width, 2 * width));
  w3 = register_module("w3", nn::Linear(width, width));
}

torch::Tensor SwiGluImpl::forward(const torch::Tensor& x) {
  const auto uv = w12(x).chunk(2, -1);
  return w3(torch::silu(uv[0]) * uv[1]);
}

torch::Tensor modulate(const torch::Tensor& x, const torch::Tensor& shift, const torch::Tensor& scale) {
  return x * (1 + scale.unsqueeze(1)) + shift.unsqueeze(1);
}

DitBlockImpl::DitBlockImpl(const PlannerConfig& c, bool cross) : cross_attention(cross) {
  norm1 = register_module("norm1", vlm::Qwen2RmsNorm(c.width, kRmsEps));
  norm2 = register_module("norm2", vlm::Qwen2RmsNorm(c.width, kRmsEps));
  attention = register_module("attention", DitAttention(c));
  mlp = register_module("mlp", SwiGlu(c.width));
  adaln = register_module("adaln", zero_adaln(c.width, 6));
}

torch::Tensor DitBlockImpl::forward(const torch::Tensor& x, const torch::Tensor& c, const vlm::RopeTables& rope,
                                    const CrossKeysValues* cross) {
  require((cross != nullptr) == cross_attention, "DiT block: a {} block {} condition keys and values",
          cross_attention ? "cross-attention" : "self-attention", cross_attention ? "needs" : "takes no");
  const auto m = adaln->forward(c).chunk(6, 1);  // shift1, scale1, gate1, shift2, scale2, gate2
  torch::Tensor h = x + m[2].unsqueeze(1) * attention(modulate(norm1(x), m[0], m[1]), rope, cross);
  return h + m[5].unsqueeze(1) * mlp(modulate(norm2(h), m[3], m[4]));
}

FinalLayerImpl::FinalLayerImpl(const PlannerConfig& c) {
  norm = register_module("norm", vlm::Qwen2RmsNorm(c.width, kRmsEps));
  adaln = register_module("adaln", zero_adaln(c.width, 2));
  linear = register_module("linear", nn::Linear(c.width, c.output_dim));
}

torch::Tensor FinalLayerImpl::forward(const torch::Tensor& x, const torch::Tensor& c) {
  const auto m = adaln->forward(c).chunk(2, 1);  // shift, scale
  return linear(modulate(norm(x), m[0], m[1]));
}

}  // namespace sgdrive::planner
