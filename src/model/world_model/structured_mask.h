// The structured block-wise attention mask (docs/reference/sgdrive.md §5): causal over the whole sequence, each
// query block bidirectional inside, no attention across categories, temporal attention inside a
// category (future scene → current scene, future agents → current agents); built per sample and
// ANDed with the key padding mask (§5.1b [D]).
#pragma once

#include <torch/torch.h>

#include <array>
#include <cstdint>
#include <vector>

#include "model/world_model/world_model_config.h"

namespace sgdrive::world_model {

// A half-open range of sequence positions.
struct Span {
  int64_t begin = 0, end = 0;
  int64_t size() const { return end - begin; }
};

// Where each query group sits in one sample's token sequence (empty spans for disabled groups).
struct QueryLayout {
  std::array<Span, kQueryGroups> groups;
  const Span& operator[](QueryGroup g) const { return groups[static_cast<int>(g)]; }
  Span& operator[](QueryGroup g) { return groups[static_cast<int>(g)]; }
};

// From one sample's token ids: the <WORLD TOKEN> positions split in order into occ / agent / goal,
// the <DREAM TOKEN> positions into occ_future / agent_future (§5.1b). An Error unless the counts
// match `counts` and each block is contiguous.
QueryLayout find_query_layout(const std::vector<int64_t>& token_ids, int64_t world_token_id,
                              int64_t dream_token_id, const QueryCounts& counts);

// True = row (query position) may attend to column (key position): bool [N, N] on the CPU. Causal
// mode: lower-triangular. Structured mode: the table of §5.1.
torch::Tensor allowed_attention(const QueryLayout& layout, int64_t length, const MaskConfig& config);

// The additive mask of §5.2 for a batch: [B, 1, N, N] of `dtype` on `device`, 0 where allowed and
// finfo(dtype).min (finite, so a fully blocked padding row gives no NaN) where blocked.
// `key_valid`: bool [B, N], false at padding positions; `layouts`: one per sample.
torch::Tensor attention_bias(const std::vector<QueryLayout>& layouts, const torch::Tensor& key_valid,
                             const MaskConfig& config, torch::Dtype dtype = torch::kFloat32,
                             torch::Device device = torch::kCPU);

}  // namespace sgdrive::world_model
