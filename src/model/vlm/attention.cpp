#include "model/vlm/attention.h"

#include <cmath>

#include "common/error.h"

namespace sgdrive::vlm {

namespace {

// Query rows per chunk so one chunk's float32 scores stay near 256 MB: a 5k-token prefill of the
// 2B model would otherwise hold 12 × 5000² floats (1.2 GB) per layer at once. Under a mask, at most
// kMaskedChunk rows, so that the keys no row of a chunk may see can be dropped (keys_seen): a
// causal mask then costs about half the L×L square (measured: 256 rows beat 128 and one chunk on
// the tiny 847-token prefill).
constexpr int64_t kMaskedChunk = 256;

int64_t query_chunk(int64_t batch, int64_t heads, int64_t keys, bool masked) {
  const int64_t budget = int64_t(64) << 20;  // floats
  const int64_t rows = std::max<int64_t>(1, budget / std::max<int64_t>(1, batch * heads * keys));
  return masked ? std::min(kMaskedChunk, rows) : rows;
}

// A mask entry below this blocks its key: -inf, or the float / bfloat16 lowest that HF-style masks
// use (docs/reference/sgdrive.md §5.2). Such a key's exp(score + mask - row max) is exactly 0 in float32.
constexpr double kBlocked = -1e38;

// Keys 0 .. n-1 hold every key some row of mask_rows [B|1, H|1, rows, S] may see: those past it add
// exactly 0 to each softmax sum and 0 · v to each output, so leaving them out changes nothing. A row
// that sees no key at all softmaxes uniformly over every key, so such a chunk keeps them all.
int64_t keys_seen(const torch::Tensor& mask_rows) {
  const int64_t all = mask_rows.size(3);
  const torch::Tensor allowed = mask_rows.gt(kBlocked);
  if (!allowed.any(-1).all().item<bool>()) return all;
  const torch::Tensor seen = allowed.flatten(0, 2).any(0);  // [S]
  return seen.nonzero().max().item<int64_t>() + 1;
}

}  // namespace

std::vector<AttentionChunk> attention_chunks(int64_t batch, int64_t heads, int64_t length, int64_t keys,
                                             const torch::Tensor& mask) {
  const int64_t chunk = query_chunk(batch, heads, keys, mask.defined());
  std::vector<AttentionChunk> chunks;
  for (int64_t begin = 0; begin < length; begin += chunk) {
    const int64_t rows = std::min(chunk, length - begin);
    chunks.push_back({begin, rows, mask.defined() ? keys_seen(mask.narrow(2, begin, rows)) : keys});
  }
  return chunks;
}

double scored_pairs(const torch::Tensor& mask, int64_t heads) {
  double pairs = 0;
  for (const AttentionChunk& c : attention_chunks(mask.size(0), heads, mask.size(2), mask.size(3), mask))
    pairs += double(c.rows) * double(c.keys);
  return pairs;
}

torch::Tensor attention(const torch::Tensor& q, const torch::Tensor& k, const torch::Tensor& v,
                        const torch::Tensor& mask) {
  const int64_t B = q.size(0), H = q.size(1), L = q.size(2), D = q.size(3);
  const int64_t Hkv = k.size(1), S = k.size(2), group = H / Hkv;
  require(H % Hkv == 0, "attention: {} query heads do not share {} KV heads evenly", H, Hkv);
  if (mask.defined()) {
    require(mask.dim() == 4 && mask.is_floating_point(), "attention mask must be a 4-D float tensor, got {}-D",
            mask.dim());
    require((mask.size(0) == 1 || mask.size(0) == B) && (mask.size(1) == 1 || mask.size(1) == H) &&
                mask.size(2) == L && mask.size(3) == S,
            "attention mask has shape [{}, {}, {}, {}], expected [{}, 1 or {}, {}, {}]", mask.size(0), mask.size(1),
            mask.size(2), mask.size(3), B, H, L, S);
  }
  // The `group` query heads of one KV head are stacked along the rows, so each KV head is used by
  // one matmul without copying K/V `group` times.
  const torch::Tensor kt = k.transpose(-1, -2);
  const double scale = 1.0 / std::sqrt(double(D));
  std::vector<torch::Tensor> outputs;
  for (const AttentionChunk& c : attention_chunks(B, H, L, S, mask)) {
    // Scaling q (rows × D) is cheaper than scaling the scores (rows × S); the mask is added in place.
    torch::Tensor qc = (q.narrow(2, c.begin, c.rows) * scale).reshape({B, Hkv, group * c.rows, D});
    torch::Tensor scores = torch::matmul(qc, kt.narrow(-1, 0, c.keys)).view({B, H, c.rows, c.keys}).to(torch::kFloat);
    if (mask.defined()) scores.add_(mask.narrow(2, c.begin, c.rows).narrow(3, 0, c.keys));
    torch::Tensor probs = torch::softmax(scores, -1).to(q.scalar_type()).view({B, Hkv, group * c.rows, c.keys});
    outputs.push_back(torch::matmul(probs, v.narrow(2, 0, c.keys)).view({B, H, c.rows, D}));
  }
  return outputs.size() == 1 ? outputs[0] : torch::cat(outputs, 2);
}

torch::Tensor causal_mask(int64_t length, int64_t past, const torch::TensorOptions& options) {
  torch::Tensor allowed = torch::ones({length, past + length}, options.dtype(torch::kBool)).tril(past);
  return torch::zeros({length, past + length}, options)
      .masked_fill(allowed.logical_not(), -std::numeric_limits<float>::infinity())
      .view({1, 1, length, past + length});
}

RopeTables rope_tables(const torch::Tensor& positions, int64_t head_dim, double theta) {
  auto f32 = torch::TensorOptions().dtype(torch::kFloat).device(positions.device());
  torch::Tensor exponent = torch::arange(0, head_dim, 2, f32) / double(head_dim);
  torch::Tensor inv_freq = 1.0 / torch::pow(theta, exponent);                        // [D/2]
  torch::Tensor angles = positions.to(torch::kFloat).unsqueeze(-1) * inv_freq;         // [B, L, D/2]
  torch::Tensor doubled = torch::cat({angles, angles}, -1).unsqueeze(1);               // [B, 1, L, D]
  return {doubled.cos(), doubled.sin()};
}

torch::Tensor apply_rope(const torch::Tensor& x, const RopeTables& rope) {
  const int64_t half = x.size(-1) / 2;
  torch::Tensor rotated = torch::cat({-x.narrow(-1, half, half), x.narrow(-1, 0, half)}, -1);
  return x * rope.cos.to(x.scalar_type()) + rotated * rope.sin.to(x.scalar_type());
}

}  // namespace sgdrive::vlm
