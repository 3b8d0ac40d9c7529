#include "model/world_model/world_queries.h"

#include "common/error.h"

namespace sgdrive::world_model {

namespace nn = torch::nn;

static nn::Sequential two_layer_mlp(int64_t in, int64_t mid, int64_t out) {
  return nn::Sequential(nn::Linear(in, mid), nn::ReLU(), nn::Linear(mid, out));
}

VisualCrossAttentionImpl::VisualCrossAttentionImpl(int64_t d, const WorldEncoderConfig& config)
    : residual_(config.residual) {
  attention = register_module("attention", nn::ModuleList());
  mlp = register_module("mlp", nn::ModuleList());
  bottleneck = register_module("bottleneck", nn::ModuleList());
  for (int i = 0; i < config.layers; ++i) {
    attention->push_back(nn::MultiheadAttention(nn::MultiheadAttentionOptions(d, config.heads)));
    mlp->push_back(two_layer_mlp(d, d, d));
    bottleneck->push_back(two_layer_mlp(d, d / 2, d));
  }
  if (residual_) {
    norms = register_module("norms", nn::ModuleList());
    for (int i = 0; i < 3 * config.layers; ++i) norms->push_back(nn::LayerNorm(nn::LayerNormOptions({d})));
  }
}

torch::Tensor VisualCrossAttentionImpl::forward(torch::Tensor q, const torch::Tensor& visual) {
  // torch's MultiheadAttention is sequence-first: [L, B, d].
  const torch::Tensor v = visual.transpose(0, 1);
  size_t sublayer = 0;
  auto apply = [&](const torch::Tensor& q, const torch::Tensor& update) {
    return residual_ ? norms[sublayer++]->as<nn::LayerNorm>()->forward(q + update) : update;
  };
  for (size_t i = 0; i < attention->size(); ++i) {
    q = apply(q, std::get<0>(attention[i]->as<nn::MultiheadAttention>()->forward(q.transpose(0, 1), v, v, {}, false))
                     .transpose(0, 1));
    q = apply(q, mlp[i]->as<nn::Sequential>()->forward(q));
    q = apply(q, bottleneck[i]->as<nn::Sequential>()->forward(q));
  }
  return q;
}

WorldQueryEncoderImpl::WorldQueryEncoderImpl(const WorldModelConfig& c) {
  const int64_t d = c.hidden;
  const QueryCounts& counts = c.queries;
  occ_tokens_ = counts.occ;
  world_queries = register_parameter("world_queries", torch::randn({1, counts.world_tokens(), d}) * 0.02);
  world_stack = register_module("world_stack", VisualCrossAttention(d, c.encoder));
  if (counts.dream_world) {
    dream_queries = register_parameter("dream_queries", torch::randn({1, counts.dream_tokens(), d}) * 0.02);
    dream_stack = register_module("dream_stack", VisualCrossAttention(d, c.encoder));
  }
  ego_mlp = register_module("ego_mlp", nn::Sequential(nn::Linear(c.encoder.ego_dim, d), nn::GELU(),
                                                      nn::LayerNorm(nn::LayerNormOptions({d})), nn::Linear(d, d)));
  ego_fusion = register_module("ego_fusion", nn::Linear(2 * d, d));
  history_mlp = register_module("history_mlp", two_layer_mlp(c.encoder.history_dim, d, d));
  init_world_weights(*this, c.linear_init_std);
}

torch::Tensor WorldQueryEncoderImpl::encode(const torch::Tensor& bank, VisualCrossAttention& stack,
                                            const torch::Tensor& visual, const torch::Tensor& ego_feature,
                                            const torch::Tensor& history_feature) {
  const int64_t B = visual.size(0), Q = bank.size(1);
  torch::Tensor q = stack->forward(bank.expand({B, Q, bank.size(2)}), visual);  // a [1, Q, d] bank or one per sample
  q = ego_fusion->forward(torch::cat({q, ego_feature.unsqueeze(1).expand({B, Q, ego_feature.size(1)})}, 2));
  return q + history_feature.unsqueeze(1);
}

// bank [1, Q, d] with seeds [B, agents, d] added to its rows occ_tokens … occ_tokens + agents.
static torch::Tensor seeded_bank(const torch::Tensor& bank, int64_t occ_tokens, const torch::Tensor& seeds) {
  const int64_t agents = seeds.size(1), B = seeds.size(0), Q = bank.size(1);
  require(seeds.dim() == 3 && occ_tokens + agents <= Q, "world-query encoder: agent seeds must be [B, agent tokens, d]");
  const torch::Tensor rows = bank.expand({B, Q, bank.size(2)});
  return torch::cat({rows.narrow(1, 0, occ_tokens), rows.narrow(1, occ_tokens, agents) + seeds,
                     rows.narrow(1, occ_tokens + agents, Q - occ_tokens - agents)},
                    1);
}

EncodedQueries WorldQueryEncoderImpl::forward(const torch::Tensor& visual, const torch::Tensor& ego,
                                              const torch::Tensor& history, const torch::Tensor& agent_seeds,
                                              bool seed_dream) {
  require(visual.dim() == 3 && visual.size(2) == world_queries.size(2),
          "world-query encoder: visual tokens must be [B, S, {}]", world_queries.size(2));
  require(ego.dim() == 2 && history.dim() == 2 && ego.size(0) == visual.size(0) && history.size(0) == visual.size(0),
          "world-query encoder: ego and history must be [B, features] with the visual batch size");
  const torch::Tensor e = ego_mlp->forward(ego), h = history_mlp->forward(history);
  EncodedQueries out;
  require(!agent_seeds.defined() || agent_seeds.size(0) == visual.size(0),
          "world-query encoder: agent seeds must be [B, agent tokens, d] with the visual batch size");
  const bool seeded = agent_seeds.defined();
  out.world = encode(seeded ? seeded_bank(world_queries, occ_tokens_, agent_seeds) : world_queries, world_stack,
                     visual, e, h);
  if (dream_stack)
    out.dream = encode(seeded && seed_dream ? seeded_bank(dream_queries, occ_tokens_, agent_seeds) : dream_queries,
                       dream_stack, visual, e, h);
  return out;
}

void init_world_weights(nn::Module& module, double linear_std) {
  torch::NoGradGuard no_grad;
  for (auto& m : module.modules(/*include_self=*/false)) {
    if (auto* linear = m->as<nn::Linear>()) {
      if (linear_std == 0) continue;
      linear->weight.normal_(0, linear_std);
      if (linear->bias.defined()) linear->bias.zero_();
    } else if (auto* conv = m->as<nn::Conv2d>()) {
      nn::init::kaiming_normal_(conv->weight, 0, torch::kFanOut, torch::kReLU);
      if (conv->bias.defined()) conv->bias.zero_();
    }
  }
}

torch::Tensor query_positions(const std::vector<QueryLayout>& layouts) {
  std::vector<torch::Tensor> rows;
  for (const QueryLayout& layout : layouts) {
    std::vector<torch::Tensor> spans;
    for (const Span& s : layout.groups) spans.push_back(torch::arange(s.begin, s.end, torch::kInt64));
    rows.push_back(torch::cat(spans));
    require(rows.back().size(0) == rows.front().size(0), "query positions: samples hold {} and {} query tokens",
            rows.front().size(0), rows.back().size(0));
  }
  return torch::stack(rows);
}

torch::Tensor replace_query_embeddings(const torch::Tensor& embeddings, const torch::Tensor& positions,
                                       const torch::Tensor& queries) {
  const int64_t d = embeddings.size(2);
  const torch::Tensor index = positions.to(embeddings.device()).unsqueeze(2).expand({-1, -1, d});
  const torch::Tensor keep = torch::ones_like(embeddings).scatter(1, index, 0.0);
  return embeddings * keep + torch::zeros_like(embeddings).scatter(1, index, queries.to(embeddings.dtype()));
}

QueryStates split_query_states(const torch::Tensor& query_rows, const QueryCounts& counts) {
  QueryStates states;
  int64_t at = 0;
  for (QueryGroup g : kAllQueryGroups) {
    const int64_t n = group_tokens(counts, g);
    if (n > 0 && at + n <= query_rows.size(1)) states.groups[static_cast<int>(g)] = query_rows.narrow(1, at, n);
    at += n;
  }
  require(at == query_rows.size(1), "query states: {} query rows for {} query tokens", query_rows.size(1), at);
  return states;
}

QueryStates gather_query_states(const torch::Tensor& hidden, const torch::Tensor& positions,
                                const QueryCounts& counts) {
  const int64_t d = hidden.size(2);
  return split_query_states(hidden.gather(1, positions.to(hidden.device()).unsqueeze(2).expand({-1, -1, d})), counts);
}

}  // namespace sgdrive::world_model
