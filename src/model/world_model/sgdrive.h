// SGDrive's stage-1 network (docs/reference/sgdrive.md §1, §3–§7): the InternVL3 backbone, the world-query
// encoder whose output replaces the query placeholders' embeddings, one prefill under the
// attention mask of `mask_mode`, the query states gathered per group, and the heads over them.
//
//   SGDrive model(vlm_config, world_config);
//   SGDriveOutput out = model->forward(batch);          // hidden states + query states
//   Stage1Loss loss = stage1_loss(*model, batch, out, generator, /*world=*/true);
#pragma once

#include <torch/torch.h>

#include "model/vlm/internvl.h"
#include "model/world_model/image_object_head.h"
#include "model/world_model/loss_share.h"
#include "model/world_model/world_batch.h"
#include "model/world_model/world_heads.h"
#include "model/world_model/world_queries.h"

namespace sgdrive::world_model {

struct SGDriveOutput {
  torch::Tensor hidden;  // [B, L, d] after the final RMSNorm (§3); undefined under SGDriveRows::queries
  QueryStates states;    // the query slots per group (empty in a text-only batch)
};

// Which final hidden states SGDriveImpl::forward computes: every row's (training's text loss,
// decoding after the prompt) or the query rows' alone (inference and the stage-2 cache, which read
// nothing else): the last decoder layer then runs on the query rows only.
enum class SGDriveRows { all, queries };

// Query selection (AgentHeadConfig::query_selection): the `count` tokens of newest [B, T, d] that
// the image object head calls most likely an agent (1 − p(no object)), as seeds for the agent
// queries, and their proposed centres, without gradient (the proposals stay the pretraining's).
// suppression_m > 0: a token proposing a centre within that distance of a better one's is taken
// only when fewer than `count` tokens are left otherwise (AgentHeadConfig::selection_suppression_m).
struct SelectedTokens {
  torch::Tensor seeds, references;  // [B, count, d], [B, count, 2]
};
SelectedTokens select_agent_tokens(ImageObjectHeadImpl& head, const torch::Tensor& newest, int64_t count,
                                   double suppression_m = 0);
// The ego's displacement over horizon_s [B, 2], driving on at its current velocity (ego [B, 11],
// §2.3), in the current ego frame: what moves the future agents' references
// (AgentHeadConfig::future_selection, WorldHeadsImpl::forward).
torch::Tensor ego_displacement(const torch::Tensor& ego, double horizon_s);

class SGDriveImpl : public torch::nn::Module {
 public:
  SGDriveImpl(const vlm::VlmConfig& vlm_config, const WorldModelConfig& world_config);

  // §10 steps 1–4 (§1's data flow): the batch's tiles through the vision tower and projector, the
  // token embeddings with the image rows, the encoded queries in the query rows (when the batch has
  // query blocks), one prefill with the structured or causal mask ANDed with the padding.
  // `cache`: filled with the prefill's keys and values, for decoding after it. `images`: the
  // tiles' embeddings [B·tiles, T, d] when they were computed before (a frame seen already);
  // undefined: encode_images(batch.pixel_values). `rows`: SGDriveRows::queries needs query blocks
  // and no cache.
  SGDriveOutput forward(const WorldBatch& batch, vlm::KvCache* cache = nullptr, const torch::Tensor& images = {},
                        SGDriveRows rows = SGDriveRows::all);

  const WorldModelConfig& config() const { return config_; }

  vlm::InternVL vlm{nullptr};
  WorldQueryEncoder encoder{nullptr};
  WorldHeads heads{nullptr};
  ImageObjectHead image_objects{nullptr};  // with agent.query_selection: scores the newest frame's tokens

 private:
  WorldModelConfig config_;
};
TORCH_MODULE(SGDrive);

// The assistant's answer to a batch of one prompt (its chat up to the assistant header, §2.5): the
// prefill of forward(), then greedy tokens until a stop id or `max_new_tokens`. The answer rows
// are plain causal under either mask_mode (§5.1), so each new token attends to everything before.
// `keep_going`, `choose` (greedy when empty): as in InternVLImpl::decode.
std::vector<int64_t> generate_answer(SGDriveImpl& model, const WorldBatch& prompt, int max_new_tokens,
                                     const std::vector<int64_t>& stop_ids,
                                     const vlm::TokenPredicate& keep_going = nullptr,
                                     const vlm::TokenChooser& choose = nullptr);

// §7 L_text: next-token cross-entropy at the positions whose label is not kIgnoreLabel, averaged
// over them (the whole batch's, with `share`: loss_share.h). hidden [B, L, d], labels [B, L]; the
// LM head runs on the labelled rows only.
torch::Tensor text_loss(vlm::InternVLImpl& vlm, const torch::Tensor& hidden, const torch::Tensor& labels,
                        const LossShare& share = {});

struct Stage1Loss {
  torch::Tensor text;   // undefined when the batch has no labelled token
  WorldLoss world;      // terms undefined unless `world`
  torch::Tensor total;  // text_weight · L_text + the weighted world terms (§7)
};

// The stage-1 objective of one batch: the text loss (stage 1a and 1b) plus, with `world`, the heads'
// losses against batch.targets (stage 1b). `share`: this rank's rows of a distributed micro-batch.
Stage1Loss stage1_loss(SGDriveImpl& model, const WorldBatch& batch, const SGDriveOutput& output,
                       torch::Generator& generator, bool world, const LossShare& share = {});

}  // namespace sgdrive::world_model
