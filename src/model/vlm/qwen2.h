// Qwen2 decoder (docs/reference/internvl3.md §3): RMSNorm, GQA self-attention with q/k/v biases and rotate-half
// RoPE, SwiGLU MLP, untied LM head. Module and parameter names are the checkpoint's (§5.4).
#pragma once

#include <torch/torch.h>

#include <vector>

#include "model/vlm/attention.h"
#include "model/vlm/vlm_config.h"

namespace sgdrive::vlm {

// Keys (after RoPE) and values of every layer for the tokens seen so far (§3: "KV cache stores k
// after RoPE"); grows along the sequence dimension with each forward call given it.
struct KvCache {
  std::vector<torch::Tensor> keys, values;  // per layer: [B, kv_heads, length, head_dim]
  int64_t length() const { return keys.empty() || !keys[0].defined() ? 0 : keys[0].size(2); }
};

// What one decoder call attends with, shared by every layer.
struct DecoderInputs {
  torch::Tensor mask;  // additive, [B, 1|heads, L, past + L]; undefined = attend to everything
  RopeTables rope;
};

// HF form: normalise in float32, cast back, then scale by the weight in the activation dtype.
class Qwen2RmsNormImpl : public torch::nn::Module {
 public:
  Qwen2RmsNormImpl(int64_t width, double eps);
  torch::Tensor forward(const torch::Tensor& x);

  torch::Tensor weight;

 private:
  double eps_;
};
TORCH_MODULE(Qwen2RmsNorm);

class Qwen2AttentionImpl : public torch::nn::Module {
 public:
  explicit Qwen2AttentionImpl(const LlmConfig& config);
  // x [B, L, hidden]; when `cache_keys` / `cache_values` are given, the new keys and values are
  // appended to them and attention runs over all of them. rows: undefined = every row attends;
  // else int64 [B, K]: only those rows attend (keys and values still come from every row), and the
  // output is [B, K, hidden].
  torch::Tensor forward(const torch::Tensor& x, const DecoderInputs& inputs, torch::Tensor* cache_keys,
                        torch::Tensor* cache_values, const torch::Tensor& rows = {});

  torch::nn::Linear q_proj{nullptr}, k_proj{nullptr}, v_proj{nullptr}, o_proj{nullptr};

 private:
  int64_t heads_, kv_heads_, head_dim_;
};
TORCH_MODULE(Qwen2Attention);

class Qwen2MlpImpl : public torch::nn::Module {
 public:
  explicit Qwen2MlpImpl(const LlmConfig& config);
  torch::Tensor forward(const torch::Tensor& x);  // down(silu(gate(x)) ⊙ up(x))

  torch::nn::Linear gate_proj{nullptr}, up_proj{nullptr}, down_proj{nullptr};
};
TORCH_MODULE(Qwen2Mlp);

class Qwen2DecoderLayerImpl : public torch::nn::Module {
 public:
  explicit Qwen2DecoderLayerImpl(const LlmConfig& config);
  // rows as in Qwen2Attention: the output holds those rows only.
  torch::Tensor forward(const torch::Tensor& x, const DecoderInputs& inputs, torch::Tensor* cache_keys,
                        torch::Tensor* cache_values, const torch::Tensor& rows = {});

  Qwen2Attention self_attn{nullptr};
  Qwen2Mlp mlp{nullptr};
  Qwen2RmsNorm input_layernorm{nullptr}, post_attention_layernorm{nullptr};
};
TORCH_MODULE(Qwen2DecoderLayer);

// `language_model.model`: embeddings, decoder layers, final norm.
class Qwen2ModelImpl : public torch::nn::Module {
 public:
  explicit Qwen2ModelImpl(const LlmConfig& config);
  // embeddings [B, L, hidden] → hidden states after the final RMSNorm [B, L, hidden].
  // mask: undefined → causal; else additive [B, 1|heads, L, past + L] float (0 / -inf).
  // positions: undefined → past .. past + L - 1; else int64 [B, L] or [L].
  // cache: undefined → none; else extended by these L tokens (past = cache->length()).
  // rows: undefined → every row's state; else int64 [B, K] → the states of those rows only
  // [B, K, hidden]. The last layer then runs its queries, attention output and MLP on those rows
  // alone (HF's logits_to_keep, for the hidden states); every layer's keys and values, and the
  // cache, still cover all L rows.
  torch::Tensor forward(const torch::Tensor& embeddings, const torch::Tensor& mask = {},
                        const torch::Tensor& positions = {}, KvCache* cache = nullptr, const torch::Tensor& rows = {});

  torch::nn::Embedding embed_tokens{nullptr};
  torch::nn::ModuleList layers{nullptr};
  Qwen2RmsNorm norm{nullptr};

 private:
  LlmConfig config_;
};
TORCH_MODULE(Qwen2Model);

// `language_model`: the decoder and its (untied) LM head.
class Qwen2ForCausalLmImpl : public torch::nn::Module {
 public:
  explicit Qwen2ForCausalLmImpl(const LlmConfig& config);

  Qwen2Model model{nullptr};
  torch::nn::Linear lm_head{nullptr};
};
TORCH_MODULE(Qwen2ForCausalLm);

// hidden [B, L, H] at positions [B, K] (int64) → [B, K, H].
torch::Tensor gather_positions(const torch::Tensor& hidden, const torch::Tensor& positions);

}  // namespace sgdrive::vlm
