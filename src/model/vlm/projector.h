// From vision features to LLM tokens (docs/reference/internvl3.md §2.2–§2.3): pixel shuffle, then `mlp1`.
#pragma once

#include <torch/torch.h>

#include "model/vlm/vlm_config.h"

namespace sgdrive::vlm {

// Pixel shuffle v2 (§2.2): f [B, rows, columns, C] → [B, (rows/s)·(columns/s), s²·C] with
//   y[b, R·(columns/s) + C', j·s·C + k·C + ch] = f[b, s·R + j, s·C' + k, ch],   j, k < s,
// i.e. each token concatenates its s×s neighbourhood row by row (top-left, top-right, ...).
torch::Tensor pixel_shuffle_v2(const torch::Tensor& features, int64_t factor);

// `mlp1`: Sequential{0: LayerNorm(s²·width), 1: Linear(→ hidden), 2: GELU (erf), 3: Linear(hidden → hidden)}.
torch::nn::Sequential make_projector(const VlmConfig& config);

}  // namespace sgdrive::vlm
