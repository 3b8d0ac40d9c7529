// SGDrive's world queries (docs/reference/sgdrive.md §3, §4): two learnable banks (world = occ | agent | goal,
// dream = future occ | future agent), the world-query encoder that fills them with visual, ego and
// history priors, and their placement into the LLM's input embeddings.
#pragma once

#include <torch/torch.h>

#include <vector>

#include "model/world_model/structured_mask.h"
#include "model/world_model/world_model_config.h"

namespace sgdrive::world_model {

// §4.2 step 1 (`WmEncoder`): `layers` × [q ← MHA(q, V, V); q ← Linear(d,d) → ReLU → Linear(d,d);
// q ← Linear(d,d/2) → ReLU → Linear(d/2,d)], with no residual connection and no normalisation
// anywhere (the released code's block, reproduced exactly; `residual` adds both, post-norm, see
// its comment).
class VisualCrossAttentionImpl : public torch::nn::Module {
 public:
  VisualCrossAttentionImpl(int64_t width, const WorldEncoderConfig& config);
  // queries [B, Q, d], visual [B, S, d] → [B, Q, d].
  torch::Tensor forward(torch::Tensor queries, const torch::Tensor& visual);

  torch::nn::ModuleList attention{nullptr}, mlp{nullptr}, bottleneck{nullptr};
  torch::nn::ModuleList norms{nullptr};  // with `residual`: one LayerNorm per sublayer, in order

 private:
  bool residual_ = false;
};
TORCH_MODULE(VisualCrossAttention);

struct EncodedQueries {
  torch::Tensor world;  // [B, occ + agent + goal, d]
  torch::Tensor dream;  // [B, occ + agent, d]; undefined without dream_world
};

// The world-query encoder of §4.2: per bank its own cross-attention stack; then the shared ego
// fusion q ← Linear(2d → d)(concat[q, MLP_ego(ego)]) and history fusion q ← q + MLP_hist(history).
class WorldQueryEncoderImpl : public torch::nn::Module {
 public:
  explicit WorldQueryEncoderImpl(const WorldModelConfig& config);
  // visual [B, S, d] (the projector's output), ego [B, ego_dim], history [B, history_dim];
  // agent_seeds [B, agent tokens, d] (query selection) are added to the agent rows of the world
  // bank, and with seed_dream to those of the dream bank too.
  EncodedQueries forward(const torch::Tensor& visual, const torch::Tensor& ego, const torch::Tensor& history,
                         const torch::Tensor& agent_seeds = {}, bool seed_dream = false);

  torch::Tensor world_queries, dream_queries;  // [1, Q, d], N(0, 0.02) (§4.1)
  VisualCrossAttention world_stack{nullptr}, dream_stack{nullptr};
  torch::nn::Sequential ego_mlp{nullptr}, history_mlp{nullptr};
  torch::nn::Linear ego_fusion{nullptr};

 private:
  int64_t occ_tokens_ = 0;
  torch::Tensor encode(const torch::Tensor& bank, VisualCrossAttention& stack, const torch::Tensor& visual,
                       const torch::Tensor& ego_feature, const torch::Tensor& history_feature);
};
TORCH_MODULE(WorldQueryEncoder);

// §4.2 initialisation at stage-1 start: every Linear (MHA out_proj included) N(0, linear_std) with
// bias 0 (the released code's 0.01, kReleasedLinearStd); linear_std = 0 keeps torch's default for
// the Linears instead. Every Conv2d Kaiming-normal (fan_out, relu) with bias 0. The MHA's packed
// q/k/v projection keeps the PyTorch default. Applied to the encoder and to each head.
void init_world_weights(torch::nn::Module& module, double linear_std);  // its submodules (callable from a constructor)

// The query slots of each sample, in group order occ, agent, goal, occ_future, agent_future:
// int64 [B, Q] (every layout must hold the same number of query tokens).
torch::Tensor query_positions(const std::vector<QueryLayout>& layouts);

// §3: the query tokens' own input embeddings are multiplied by 0 and replaced by the encoded
// queries. embeddings [B, N, d], positions [B, Q] (query_positions), queries [B, Q, d] (world then
// dream, concatenated) → [B, N, d]. The other rows pass through unchanged.
torch::Tensor replace_query_embeddings(const torch::Tensor& embeddings, const torch::Tensor& positions,
                                       const torch::Tensor& queries);

// The LLM's hidden states at the query slots, split by group (undefined for empty groups).
struct QueryStates {
  std::array<torch::Tensor, kQueryGroups> groups;  // each [B, tokens, d]
  torch::Tensor agent_references;                  // [B, agent tokens, 2] with query selection, else undefined
  torch::Tensor ego_displacement;                  // [B, 2] with future_selection (ego_displacement, sgdrive.h)
  const torch::Tensor& operator[](QueryGroup g) const { return groups[static_cast<int>(g)]; }
};
// The query rows [B, Q, d], in query_positions' order → per group [B, tokens, d].
QueryStates split_query_states(const torch::Tensor& query_rows, const QueryCounts& counts);
// hidden [B, N, d], positions [B, Q] (query_positions) → per group [B, tokens, d].
QueryStates gather_query_states(const torch::Tensor& hidden, const torch::Tensor& positions,
                                const QueryCounts& counts);

}  // namespace sgdrive::world_model
