// The LightningDiT stack of the planner (docs/reference/sgdrive.md §8.3): the timestep embedding, attention with
// QK-norm and RoPE (self over the trajectory tokens, or cross to the world-query features),
// SwiGLU, the adaLN-Zero block and the modulated final layer.
#pragma once

#include <torch/torch.h>

#include "model/planner/planner_config.h"
#include "model/vlm/attention.h"
#include "model/vlm/qwen2.h"

namespace sgdrive::planner {

// Sinusoidal features of (float) timesteps t [B] → [B, channels]: frequencies
// exp(−ln(10⁴)·i/(half − shift)), i < half = channels/2, laid out [cos | sin] when cos_first,
// else [sin | cos]. §8.3 TimestepEmbed: cos first, shift 1; §8.2 action encoder: sin first, shift 0.
torch::Tensor timestep_sinusoid(const torch::Tensor& t, int64_t channels, bool cos_first, double shift);

// §8.3: sinusoid (cos first, shift 1) → Linear(channels → W) → SiLU → Linear(W → W).
class TimestepEmbedderImpl : public torch::nn::Module {
 public:
  explicit TimestepEmbedderImpl(const PlannerConfig& config);
  torch::Tensor forward(const torch::Tensor& t);  // [B] → [B, W]

  torch::nn::Sequential mlp{nullptr};

 private:
  int64_t channels_;
};
TORCH_MODULE(TimestepEmbedder);

// A cross-attention layer's keys (after k-norm) and values over the condition tokens,
// [B, heads, S, head_dim]: constant over the denoising steps, so computed once per sample and
// sampling call (docs/reference/sgdrive.md §10 step 5).
struct CrossKeysValues {
  torch::Tensor keys, values;
};

// §8.3 attention: q/k/v/out linears with bias, per-head RMSNorm on q and k (QK-norm), RoPE on q
// and k in self-attention and on q only in cross-attention, dropout 0.
class DitAttentionImpl : public torch::nn::Module {
 public:
  explicit DitAttentionImpl(const PlannerConfig& config);
  // condition tokens [B, S, W] → this layer's cross-attention keys and values.
  CrossKeysValues keys_values(const torch::Tensor& tokens);
  // x [B, L, W]; `cross` null: self-attention over x.
  torch::Tensor forward(const torch::Tensor& x, const vlm::RopeTables& rope, const CrossKeysValues* cross);

  torch::nn::Linear q{nullptr}, k{nullptr}, v{nullptr}, out{nullptr};
  vlm::Qwen2RmsNorm q_norm{nullptr}, k_norm{nullptr};

 private:
  torch::Tensor split_heads(const torch::Tensor& x) const;  // [B, L, W] → [B, H, L, D]
  int64_t heads_, head_dim_;
};
TORCH_MODULE(DitAttention);

// §8.3 SwiGLU: Linear(W → 2W) split into (u, v) → SiLU(u)·v → Linear(W → W).
class SwiGluImpl : public torch::nn::Module {
 public:
  explicit SwiGluImpl(int64_t width);
  torch::Tensor forward(const torch::Tensor& x);

  torch::nn::Linear w12{nullptr}, w3{nullptr};
};
TORCH_MODULE(SwiGlu);

// x·(1 + scale) + shift, with shift and scale [B, W] broadcast over the tokens of x [B, L, W].
torch::Tensor modulate(const torch::Tensor& x, const torch::Tensor& shift, const torch::Tensor& scale);

// §8.3 adaLN-Zero block: (shift1, scale1, gate1, shift2, scale2, gate2) = SiLU → Linear(W → 6W)(c),
// zero-initialised, so a fresh block is the identity;
//   x ← x + gate1·Attn(modulate(RMSNorm(x), shift1, scale1))
//   x ← x + gate2·SwiGLU(modulate(RMSNorm(x), shift2, scale2)).
class DitBlockImpl : public torch::nn::Module {
 public:
  DitBlockImpl(const PlannerConfig& config, bool cross_attention);
  // x [B, L, W], c [B, W]; `cross` holds this block's keys / values when it is a cross-attention block.
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& c, const vlm::RopeTables& rope,
                        const CrossKeysValues* cross);

  const bool cross_attention;
  vlm::Qwen2RmsNorm norm1{nullptr}, norm2{nullptr};
  DitAttention attention{nullptr};
  SwiGlu mlp{nullptr};
  torch::nn::Sequential adaln{nullptr};
};
TORCH_MODULE(DitBlock);

// §8.3 final layer: RMSNorm → modulate with (shift, scale) = SiLU → Linear(W → 2W)(c), zero-initialised
// → Linear(W → output_dim).
class FinalLayerImpl : public torch::nn::Module {
 public:
  explicit FinalLayerImpl(const PlannerConfig& config);
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& c);  // [B, L, W] → [B, L, output_dim]

  vlm::Qwen2RmsNorm norm{nullptr};
  torch::nn::Sequential adaln{nullptr};
  torch::nn::Linear linear{nullptr};
};
TORCH_MODULE(FinalLayer);

}  // namespace sgdrive::planner
