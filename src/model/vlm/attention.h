// Scaled dot-product attention with an additive mask and grouped KV heads, and rotary position
// embeddings: the pieces both the vision tower and the Qwen2 decoder use.
#pragma once

#include <torch/torch.h>

#include <vector>

namespace sgdrive::vlm {

// q: [B, H, L, D]; k, v: [B, Hkv, S, D] with H a multiple of Hkv: query head h reads KV head
// h / (H / Hkv) (GQA, docs/reference/internvl3.md §3). `mask`: undefined (no mask) or an additive float mask
// broadcastable to [B, H, L, S] (0 = may attend, -inf or a large negative = blocked; docs/reference/sgdrive.md §5.2).
// Softmax runs in float32 and is cast back to q's dtype (§3). Returns [B, H, L, D].
torch::Tensor attention(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                        const torch::Tensor& mask);

// The query chunks attention() scores one at a time: rows begin .. begin+rows-1 against keys
// 0 .. keys-1, the keys past the last one the chunk's rows may see under `mask` being left out
// (exactly: they would add exp(-inf) = 0). For `batch` × `heads` queries of `length` rows and
// `keys` keys; mask as in attention(), undefined = every key.
struct AttentionChunk {
  int64_t begin, rows, keys;
};
std::vector<AttentionChunk> attention_chunks(int64_t batch, int64_t heads, int64_t length, int64_t keys,
                                             const torch::Tensor& mask);
// The query-key pairs attention() scores per batch row and query head under `mask` [1, 1, L, S],
// for `heads` query heads: Σ rows × keys over attention_chunks.
double scored_pairs(const torch::Tensor& mask, int64_t heads);

// Causal additive mask [1, 1, L, past + L] for L new tokens after `past` cached ones: query i may
// see keys 0 .. past + i.
torch::Tensor causal_mask(int64_t length, int64_t past, const torch::TensorOptions& options);

// RoPE tables for integer positions [B, L] (docs/reference/internvl3.md §3): cos and sin of the angles
// p · θ^(-2i/D), i < D/2, duplicated to D columns; computed in float32, returned as [B, 1, L, D].
struct RopeTables {
  torch::Tensor cos, sin;
};
RopeTables rope_tables(const torch::Tensor& positions, int64_t head_dim, double theta);

// x · cos + rotate_half(x) · sin, with rotate_half(t) = [-t[D/2:], t[:D/2]]; x: [B, H, L, D]. The
// tables are cast to x's dtype first, as HF does.
torch::Tensor apply_rope(const torch::Tensor& x, const RopeTables& rope);

}  // namespace sgdrive::vlm
