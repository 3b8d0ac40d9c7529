#include "model/world_model/sgdrive.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "common/error.h"
#include "features/ego_inputs.h"

namespace sgdrive::world_model {
namespace {

bool same_counts(const QueryCounts& a, const QueryCounts& b) {
  return a.occ == b.occ && a.agent == b.agent && a.goal == b.goal && a.dream_world == b.dream_world;
}

// Per sample, `count` token indices in objectness order [B, T] where a token whose proposed centre
// ([B, T, 2]) lies within `radius_m` of an already chosen one is passed over; the passed-over
// tokens fill what is left, again in objectness order. Greedy non-maximum suppression, as a
// two-stage detector applies to its proposals: the cells of one agent all propose about the
// same centre, and without it the queries start as duplicates of the nearest agent.
torch::Tensor suppressed_top(const torch::Tensor& objectness, const torch::Tensor& centres, int64_t count, double radius_m) {
  const torch::Tensor order = objectness.argsort(1, /*descending=*/true).cpu();
  const torch::Tensor xy = centres.to(torch::kCPU, torch::kFloat32).contiguous();
  const auto o = order.accessor<int64_t, 2>();
  const auto c = xy.accessor<float, 3>();
  torch::Tensor chosen = torch::empty({order.size(0), count}, torch::kLong);
  auto out = chosen.accessor<int64_t, 2>();
  for (int64_t b = 0; b < order.size(0); ++b) {
    std::vector<int64_t> kept, passed;
    for (int64_t r = 0; r < order.size(1); ++r) {
      const int64_t t = o[b][r];
      const bool near = std::any_of(kept.begin(), kept.end(), [&](int64_t k) {
        return std::hypot(c[b][t][0] - c[b][k][0], c[b][t][1] - c[b][k][1]) < radius_m;
      });
      (near ? passed : kept).push_back(t);
    }
    kept.insert(kept.end(), passed.begin(), passed.end());
    for (int64_t q = 0; q < count; ++q) out[b][q] = kept[q];
  }
  return chosen.to(objectness.device());
}

}  // namespace

torch::Tensor ego_displacement(const torch::Tensor& ego, double horizon_s) {
  return ego.narrow(1, kWorldEgoVelocity, 2) * horizon_s;  // §2.3: the velocity in the current ego frame
}

SGDriveImpl::SGDriveImpl(const vlm::VlmConfig& vlm_config, const WorldModelConfig& world_config)
    : config_(world_config) {
  require(vlm_config.llm.hidden == world_config.hidden, "SGDrive: the world model's width {} is not the LLM's {} ({}, {})",
          world_config.hidden, vlm_config.llm.hidden, world_config.name, vlm_config.name);
  vlm = register_module("vlm", vlm::InternVL(vlm_config));
  encoder = register_module("encoder", WorldQueryEncoder(world_config));
  heads = register_module("heads", WorldHeads(world_config));
  if (world_config.agent.query_selection)
    image_objects = register_module("image_objects", ImageObjectHead(world_config.hidden));
}

SelectedTokens select_agent_tokens(ImageObjectHeadImpl& head, const torch::Tensor& newest, int64_t count,
                                   double suppression_m) {
  require(count <= newest.size(1), "SGDrive: query selection needs {} agent tokens out of a tile's {}", count,
          newest.size(1));
  const ImageObjectPrediction proposals = head.forward(newest);
  const torch::Tensor objectness = 1 - proposals.logits.softmax(-1).select(-1, kAgentNoObject);
  const torch::Tensor index =
      (suppression_m > 0 ? suppressed_top(objectness, proposals.centres, count, suppression_m)
                         : std::get<1>(objectness.topk(count, 1)))
          .unsqueeze(2);
  return {newest.gather(1, index.expand({-1, -1, newest.size(2)})),
          proposals.centres.gather(1, index.expand({-1, -1, 2})).detach()};
}

SGDriveOutput SGDriveImpl::forward(const WorldBatch& batch, vlm::KvCache* cache, const torch::Tensor& encoded,
                                   SGDriveRows rows) {
  const int64_t b = batch.size();
  const bool queries_only = rows == SGDriveRows::queries;
  require(!queries_only || (!cache && batch.queries.world_tokens() > 0),
          "SGDrive: the query rows alone are computed for a batch with query blocks and without a cache");
  require(!encoded.defined() || encoded.size(0) == batch.pixel_values.size(0),
          "SGDrive: {} precomputed tile embeddings for a batch of {} tiles", encoded.defined() ? encoded.size(0) : 0,
          batch.pixel_values.size(0));
  const torch::Tensor images = encoded.defined() ? encoded : vlm->encode_images(batch.pixel_values);  // [B·tiles, T, d]
  torch::Tensor embeddings = vlm->embed(batch.input_ids, images, batch.tokens.image_context);
  const bool with_queries = batch.queries.world_tokens() > 0;
  torch::Tensor positions;
  SelectedTokens selected;
  if (with_queries) {
    require(same_counts(batch.queries, config_.queries),
            "SGDrive: the batch's query blocks are not the world model's ({} / {} / {} tokens, dream {})",
            config_.queries.occ, config_.queries.agent, config_.queries.goal, config_.queries.dream_world);
    // §4.2: V is the sample's whole visual sequence, every frame's tiles in order.
    const torch::Tensor visual = images.reshape({b, -1, images.size(2)});
    if (image_objects) {
      // The sample's last tile: its newest frame (that frame's thumbnail when it has several tiles).
      const torch::Tensor newest = images.reshape({b, -1, images.size(1), images.size(2)}).select(1, -1);
      selected = select_agent_tokens(*image_objects, newest, config_.queries.agent, config_.agent.selection_suppression_m);
    }
    const EncodedQueries q =
        encoder->forward(visual, batch.ego, batch.history, selected.seeds, config_.agent.future_selection);
    positions = query_positions(batch.layouts);
    embeddings = replace_query_embeddings(embeddings, positions, q.dream.defined() ? torch::cat({q.world, q.dream}, 1) : q.world);
  }
  const torch::Tensor mask = attention_bias(batch.layouts, batch.key_valid, config_.mask, embeddings.scalar_type(),
                                            embeddings.device());
  SGDriveOutput out;
  if (queries_only) {
    out.states = split_query_states(vlm->prefill(embeddings, mask, {}, nullptr, positions), config_.queries);
  } else {
    out.hidden = vlm->prefill(embeddings, mask, {}, cache);
    if (with_queries) out.states = gather_query_states(out.hidden, positions, config_.queries);
  }
  out.states.agent_references = selected.references;
  if (with_queries && config_.agent.future_selection)
    out.states.ego_displacement = ego_displacement(batch.ego, config_.agent.future_horizon_s);
  return out;
}

std::vector<int64_t> generate_answer(SGDriveImpl& model, const WorldBatch& prompt, int max_new_tokens,
                                     const std::vector<int64_t>& stop_ids, const vlm::TokenPredicate& keep_going,
                                     const vlm::TokenChooser& choose) {
  torch::NoGradGuard no_grad;
  require(prompt.size() == 1, "generate_answer: one prompt at a time, got a batch of {}", prompt.size());
  require(prompt.key_valid.all().item<bool>(), "generate_answer: the prompt must not be padded");
  vlm::KvCache cache;
  const SGDriveOutput out = model.forward(prompt, &cache);
  vlm::DecodeOptions options;
  options.max_new_tokens = max_new_tokens;
  options.stop_ids = stop_ids;
  options.keep_going = keep_going;
  options.choose = choose;
  options.keep_logits = false;
  return model.vlm->decode(out.hidden, cache, options).tokens;
}

torch::Tensor text_loss(vlm::InternVLImpl& vlm, const torch::Tensor& hidden, const torch::Tensor& labels,
                        const LossShare& share) {
  const torch::Tensor where = labels.ne(kIgnoreLabel).flatten().nonzero().squeeze(1);
  const torch::Tensor rows = hidden.reshape({-1, hidden.size(2)}).index_select(0, where);
  const torch::Tensor targets = labels.flatten().index_select(0, where);
  return shared_cross_entropy(vlm.logits(rows).to(torch::kFloat32), targets, torch::Tensor(), share);
}

Stage1Loss stage1_loss(SGDriveImpl& model, const WorldBatch& batch, const SGDriveOutput& output,
                       torch::Generator& generator, bool world, const LossShare& share) {
  Stage1Loss loss;
  std::vector<torch::Tensor> terms;
  // Whether the whole batch has a labelled token: every rank then takes part in the text loss.
  if (share.whole(batch.labels.ne(kIgnoreLabel).sum().item<double>()) > 0) {
    loss.text = text_loss(*model.vlm, output.hidden, batch.labels, share);
    terms.push_back(model.config().loss_weights.text * loss.text);
  }
  if (world) {
    require(batch.queries.world_tokens() > 0, "stage-1 loss: the world terms need a batch with query blocks");
    loss.world = model.heads->loss(model.heads->forward(output.states), batch.targets, generator, share);
    terms.push_back(loss.world.total);
  }
  require(!terms.empty(), "stage-1 loss: the batch has no labelled token and no world terms were asked for");
  loss.total = terms[0];
  for (size_t i = 1; i < terms.size(); ++i) loss.total = loss.total + terms[i];
  return loss;
}

}  // namespace sgdrive::world_model
