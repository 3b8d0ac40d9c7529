#include "model/world_model/world_batch.h"

#include <algorithm>

#include "common/error.h"
#include "text/chat_template.h"

namespace sgdrive::world_model {
namespace {

int64_t special_id(const Tokenizer& tokenizer, const std::string& token) {
  const std::optional<int32_t> id = tokenizer.token_to_id(token);
  require(id.has_value(), "tokenizer: no '{}' token (SGDrive needs the InternVL and world tokens, docs/reference/sgdrive.md §3)", token);
  return *id;
}

std::vector<int64_t> encode(const Tokenizer& tokenizer, const std::string& text) {
  const std::vector<int32_t> ids = tokenizer.encode(text);
  return {ids.begin(), ids.end()};
}

const std::string& turn_content(const std::vector<ChatTurn>& turns, size_t index, const char* role) {
  require(index < turns.size() && turns[index].role == role, "chat: turn {} must be the {} turn", index, role);
  return turns[index].content;
}

std::vector<int> tiles_per_frame(const WorldSample& sample, const vlm::TilingConfig& tiling) {
  std::vector<int> tiles;
  for (const Image& image : sample.images)
    tiles.push_back(vlm::tile_count(vlm::choose_tile_grid(image.width, image.height, tiling), tiling));
  return tiles;
}

torch::Tensor stack_arrays(const std::vector<const WorldExample*>& examples, int dim,
                           const float* (*row)(const WorldSample&)) {
  torch::Tensor out = torch::empty({int64_t(examples.size()), dim});
  for (size_t b = 0; b < examples.size(); ++b)
    std::copy_n(row(*examples[b]->sample), dim, out[int64_t(b)].data_ptr<float>());
  return out;
}

// Occupancy grids of the batch as [B, X, Y, Z] int64 (1 = occupied).
torch::Tensor stack_grids(const std::vector<const WorldExample*>& examples, OccupancyGrid WorldSample::*grid) {
  const OccupancyGrid& first = examples[0]->sample->*grid;
  torch::Tensor out = torch::empty({int64_t(examples.size()), first.nx, first.ny, first.nz}, torch::kLong);
  for (size_t b = 0; b < examples.size(); ++b) {
    const OccupancyGrid& g = examples[b]->sample->*grid;
    require(g.nx == first.nx && g.ny == first.ny && g.nz == first.nz && !g.cells.empty(),
            "batch: sample {} has a {}×{}×{} occupancy grid, sample {} {}×{}×{}", examples[b]->sample->token, g.nx, g.ny,
            g.nz, examples[0]->sample->token, first.nx, first.ny, first.nz);
    out[int64_t(b)].copy_(torch::from_blob(const_cast<uint8_t*>(g.cells.data()), {g.nx, g.ny, g.nz}, torch::kUInt8));
  }
  return out;
}

std::vector<AgentTruth> agent_truths(const std::vector<const WorldExample*>& examples,
                                     std::vector<AgentTarget> WorldSample::*agents) {
  std::vector<AgentTruth> truths;
  for (const WorldExample* e : examples) truths.push_back(agent_truth(e->sample->*agents));
  return truths;
}

WorldTargets batch_targets(const std::vector<const WorldExample*>& examples, const QueryCounts& queries) {
  WorldTargets t;
  if (queries.occ > 0) {
    t.occ = stack_grids(examples, &WorldSample::occupancy);
    if (queries.dream_world) t.occ_future = stack_grids(examples, &WorldSample::occupancy_future);
  }
  if (queries.agent > 0) {
    t.agent = agent_truths(examples, &WorldSample::agents);
    if (queries.dream_world) t.agent_future = agent_truths(examples, &WorldSample::agents_future);
  }
  if (queries.goal > 0) {
    t.goal = torch::empty({int64_t(examples.size()), 2});
    for (size_t b = 0; b < examples.size(); ++b) {
      t.goal[int64_t(b)][0] = float(examples[b]->sample->goal.x);
      t.goal[int64_t(b)][1] = float(examples[b]->sample->goal.y);
    }
  }
  return t;
}

}  // namespace

PromptTokens PromptTokens::from(const Tokenizer& tokenizer) {
  PromptTokens t;
  t.image_context = special_id(tokenizer, "<IMG_CONTEXT>");
  t.world = special_id(tokenizer, kWorldToken);
  t.dream = special_id(tokenizer, kDreamToken);
  t.pad = special_id(tokenizer, "<|endoftext|>");
  return t;
}

TokenizedChat tokenize_chat(const std::vector<ChatTurn>& turns, const Tokenizer& tokenizer, int tokens_per_tile,
                            const std::vector<int>& image_tiles) {
  require(turns.size() == 2 || turns.size() == 3, "chat: {} turns, expected system, user and optionally assistant",
          turns.size());
  ChatPrompt prompt;
  prompt.system = turn_content(turns, 0, "system");
  prompt.question = turn_content(turns, 1, "user");
  prompt.image_tiles = image_tiles;
  TokenizedChat chat;
  chat.ids = encode(tokenizer, build_chat_prompt(prompt, tokens_per_tile));
  chat.labels.assign(chat.ids.size(), kIgnoreLabel);
  if (turns.size() == 3) {
    // The answer and its <|im_end|> are predicted, each from the position before it.
    const std::vector<int64_t> answer = encode(tokenizer, turn_content(turns, 2, "assistant") + "<|im_end|>");
    chat.labels.back() = answer.front();
    for (size_t i = 0; i < answer.size(); ++i) {
      chat.ids.push_back(answer[i]);
      chat.labels.push_back(i + 1 < answer.size() ? answer[i + 1] : kIgnoreLabel);
    }
    const std::vector<int64_t> newline = encode(tokenizer, "\n");
    chat.ids.insert(chat.ids.end(), newline.begin(), newline.end());
    chat.labels.resize(chat.ids.size(), kIgnoreLabel);
  }
  return chat;
}

WorldExample trajectory_example(const WorldSample& sample, const BatchFormat& format) {
  // The sample's prompt holds the query blocks of its FeatureConfig; make_world_batch checks that
  // they are the format's. A text-only format drops them.
  std::vector<ChatTurn> turns = sample.conversation;
  if (format.queries.world_tokens() == 0) turns.at(1).content = strip_query_blocks(turns.at(1).content);
  return {&sample, tokenize_chat(turns, *format.tokenizer, format.tokens_per_tile, tiles_per_frame(sample, format.tiling))};
}

WorldExample qa_example(const WorldSample& sample, size_t index, const BatchFormat& format) {
  require(index < sample.qa.size(), "scene {}: no QA pair {}", sample.token, index);
  return {&sample, tokenize_chat(qa_conversation(sample.qa[index], int(sample.images.size())), *format.tokenizer,
                                 format.tokens_per_tile, tiles_per_frame(sample, format.tiling))};
}

WorldBatch make_world_batch(const std::vector<const WorldExample*>& examples, const BatchFormat& format,
                            bool with_targets) {
  require(!examples.empty(), "batch: no examples");
  const PromptTokens special = PromptTokens::from(*format.tokenizer);
  const int64_t batch = int64_t(examples.size());
  size_t length = 0;
  for (const WorldExample* e : examples) length = std::max(length, e->chat.ids.size());

  WorldBatch out;
  out.tokens = special;
  out.queries = format.queries;
  out.input_ids = torch::full({batch, int64_t(length)}, special.pad, torch::kLong);
  out.labels = torch::full({batch, int64_t(length)}, kIgnoreLabel, torch::kLong);
  out.key_valid = torch::zeros({batch, int64_t(length)}, torch::kBool);
  std::vector<torch::Tensor> tiles;
  for (int64_t b = 0; b < batch; ++b) {
    const TokenizedChat& chat = examples[b]->chat;
    const int64_t n = int64_t(chat.ids.size());
    out.input_ids[b].narrow(0, 0, n).copy_(torch::tensor(chat.ids, torch::kLong));
    out.labels[b].narrow(0, 0, n).copy_(torch::tensor(chat.labels, torch::kLong));
    out.key_valid[b].narrow(0, 0, n).fill_(true);
    out.layouts.push_back(find_query_layout(chat.ids, special.world, special.dream, format.queries));
    for (const Image& image : examples[b]->sample->images) tiles.push_back(vlm::pixel_values(image, format.tiling));
  }
  out.pixel_values = torch::cat(tiles);
  require(out.pixel_values.size(0) % batch == 0, "batch: the samples' frames give different numbers of tiles");
  out.ego = stack_arrays(examples, kWorldEgoDim, [](const WorldSample& s) { return s.ego.data(); });
  out.history = stack_arrays(examples, kHistoryDim, [](const WorldSample& s) { return s.history.data(); });
  if (with_targets) out.targets = batch_targets(examples, format.queries);
  return out;
}

}  // namespace sgdrive::world_model
