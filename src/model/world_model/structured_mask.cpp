#include "model/world_model/structured_mask.h"

#include <limits>

#include "common/error.h"

namespace sgdrive::world_model {

using torch::indexing::Slice;

namespace {

// The (query group, key group) pairs §5.1 blocks even though causality allows them.
constexpr std::pair<QueryGroup, QueryGroup> kBlocked[] = {
    {QueryGroup::kAgent, QueryGroup::kOcc},
    {QueryGroup::kGoal, QueryGroup::kOcc},
    {QueryGroup::kGoal, QueryGroup::kAgent},
    {QueryGroup::kOccFuture, QueryGroup::kAgent},
    {QueryGroup::kOccFuture, QueryGroup::kGoal},
    {QueryGroup::kAgentFuture, QueryGroup::kOcc},
    {QueryGroup::kAgentFuture, QueryGroup::kGoal},
    {QueryGroup::kAgentFuture, QueryGroup::kOccFuture},
};

// Positions of `id`, which must form one run of `count` tokens.
Span find_block(const std::vector<int64_t>& ids, int64_t id, int count, const char* name) {
  Span span;
  int64_t found = 0;
  for (int64_t i = 0; i < static_cast<int64_t>(ids.size()); ++i) {
    if (ids[i] != id) continue;
    if (found == 0) span.begin = i;
    require(i == span.begin + found, "query layout: the {} tokens are not contiguous (position {})", name, i);
    ++found;
  }
  require(found == count, "query layout: {} {} tokens in the sequence, expected {}", found, name, count);
  span.end = span.begin + found;
  return span;
}

}  // namespace

QueryLayout find_query_layout(const std::vector<int64_t>& ids, int64_t world_token_id, int64_t dream_token_id,
                              const QueryCounts& counts) {
  QueryLayout layout;
  Span world = find_block(ids, world_token_id, counts.world_tokens(), "<WORLD TOKEN>");
  Span dream = find_block(ids, dream_token_id, counts.dream_tokens(), "<DREAM TOKEN>");
  int64_t at = world.begin;
  for (QueryGroup g : {QueryGroup::kOcc, QueryGroup::kAgent, QueryGroup::kGoal}) {
    layout[g] = {at, at + group_tokens(counts, g)};
    at = layout[g].end;
  }
  at = dream.begin;
  for (QueryGroup g : {QueryGroup::kOccFuture, QueryGroup::kAgentFuture}) {
    layout[g] = {at, at + group_tokens(counts, g)};
    at = layout[g].end;
  }
  return layout;
}

torch::Tensor allowed_attention(const QueryLayout& layout, int64_t n, const MaskConfig& config) {
  torch::Tensor allow = torch::ones({n, n}, torch::kBool).tril();
  if (config.mode == MaskMode::kCausal) return allow;
  for (const Span& s : layout.groups) {
    require(s.begin >= 0 && s.end <= n, "structured mask: query span [{}, {}) outside a sequence of {}", s.begin,
            s.end, n);
    allow.index_put_({Slice(s.begin, s.end), Slice(s.begin, s.end)}, true);  // bidirectional inside a block
  }
  for (auto [row, key] : kBlocked)
    allow.index_put_({Slice(layout[row].begin, layout[row].end), Slice(layout[key].begin, layout[key].end)}, false);
  if (config.block_delimiters) {
    // The tokens between the last current group and the first future group (</world>, "\n",
    // <dream>) have seen every current query; hide them from the future queries.
    int64_t gap_begin = 0, gap_end = n;
    for (QueryGroup g : {QueryGroup::kOcc, QueryGroup::kAgent, QueryGroup::kGoal})
      if (layout[g].size() > 0) gap_begin = std::max(gap_begin, layout[g].end);
    for (QueryGroup g : {QueryGroup::kOccFuture, QueryGroup::kAgentFuture})
      if (layout[g].size() > 0) gap_end = std::min(gap_end, layout[g].begin);
    for (QueryGroup g : {QueryGroup::kOccFuture, QueryGroup::kAgentFuture})
      if (gap_begin < gap_end)
        allow.index_put_({Slice(layout[g].begin, layout[g].end), Slice(gap_begin, gap_end)}, false);
  }
  return allow;
}

torch::Tensor attention_bias(const std::vector<QueryLayout>& layouts, const torch::Tensor& key_valid,
                             const MaskConfig& config, torch::Dtype dtype, torch::Device device) {
  require(key_valid.dim() == 2 && key_valid.size(0) == static_cast<int64_t>(layouts.size()),
          "attention mask: key_valid must be [B, N] with B = {} layouts", layouts.size());
  const int64_t n = key_valid.size(1);
  std::vector<torch::Tensor> per_sample;
  for (const QueryLayout& layout : layouts) per_sample.push_back(allowed_attention(layout, n, config));
  torch::Tensor allow = torch::stack(per_sample).to(device) & key_valid.to(device, torch::kBool).view({-1, 1, n});
  const double blocked = dtype == torch::kFloat64   ? std::numeric_limits<double>::lowest()
                         : dtype == torch::kFloat16 ? -65504.0
                         : dtype == torch::kBFloat16 ? -3.3895313892515355e38
                                                     : static_cast<double>(std::numeric_limits<float>::lowest());
  torch::Tensor bias = torch::zeros(allow.sizes(), torch::TensorOptions().dtype(dtype).device(device));
  return bias.masked_fill_(allow.logical_not(), blocked).unsqueeze(1);
}

}  // namespace sgdrive::world_model
