// WorldSamples → the tensors of one SGDrive training or inference batch (docs/reference/sgdrive.md §2, §3, §5,
// §7): token ids of the chat in the internvl2_5 template with the image and query placeholders
// expanded, the labels of the text loss, the tiles of every front-camera frame, the ego inputs, the
// query layout of each sample and the heads' ground truth.
#pragma once

#include <torch/torch.h>

#include <vector>

#include "features/sample.h"
#include "model/vlm/image_preprocess.h"
#include "model/world_model/world_heads.h"
#include "text/tokenizer.h"

namespace sgdrive::world_model {

// The label of a position the text loss ignores (PyTorch's CrossEntropyLoss ignore_index).
inline constexpr int64_t kIgnoreLabel = -100;

// The special token ids a batch needs, looked up once in the tokenizer (Errors when one is missing).
struct PromptTokens {
  int64_t image_context = -1, world = -1, dream = -1;
  int64_t pad = -1;  // <|endoftext|>, Qwen2's pad token; padded positions are masked anyway
  static PromptTokens from(const Tokenizer& tokenizer);
};

// One conversation as token ids. labels[i] is the id the model must predict after position i (the
// next token) where that token belongs to the assistant's answer or its closing <|im_end|> (§7:
// system, user, the assistant header and the final newline are ignored), else kIgnoreLabel.
struct TokenizedChat {
  std::vector<int64_t> ids, labels;
};

// `turns`: system, user and optionally assistant (features/prompt.h); the user turn's i-th
// <image> expands to <img> + IMG_CONTEXT × (tokens_per_tile · image_tiles[i]) + </img>.
TokenizedChat tokenize_chat(const std::vector<ChatTurn>& turns, const Tokenizer& tokenizer, int tokens_per_tile,
                            const std::vector<int>& image_tiles);

// What turns samples into batches: the tokenizer, the tiling of the camera frames and the
// model's image tokens per tile.
struct BatchFormat {
  const Tokenizer* tokenizer = nullptr;
  vlm::TilingConfig tiling;
  int tokens_per_tile = 0;
  QueryCounts queries;  // the prompt's query blocks; all 0 = a text-only (stage-1a) batch
};

// One training example: a sample's inputs with one conversation (its trajectory chat, or one of
// its QA pairs as a chat) already tokenised.
struct WorldExample {
  const WorldSample* sample = nullptr;
  TokenizedChat chat;
};

// Its trajectory conversation (sample.conversation), with or without the query blocks of `format`.
WorldExample trajectory_example(const WorldSample& sample, const BatchFormat& format);
// QA pair `index` of the sample as a chat over the same frames, without query blocks (stage 1a).
WorldExample qa_example(const WorldSample& sample, size_t index, const BatchFormat& format);

struct WorldBatch {
  torch::Tensor input_ids;     // [B, L] int64, right-padded with PromptTokens::pad
  torch::Tensor key_valid;     // [B, L] bool, false at padding
  torch::Tensor labels;        // [B, L] int64 (TokenizedChat::labels, kIgnoreLabel at padding)
  torch::Tensor pixel_values;  // [B · tiles, 3, S, S], sample-major, frames oldest first
  torch::Tensor ego;           // [B, 11] (§2.3)
  torch::Tensor history;       // [B, 12] (§2.4)
  std::vector<QueryLayout> layouts;  // one per sample (empty spans in a text-only batch)
  WorldTargets targets;        // the groups `queries` enables
  PromptTokens tokens;         // the special ids the model looks for
  QueryCounts queries;         // the query blocks every sample holds
  int64_t size() const { return input_ids.size(0); }
};

// Every example of a batch must have the same number of tiles; `with_targets` fills `targets`.
WorldBatch make_world_batch(const std::vector<const WorldExample*>& examples, const BatchFormat& format,
                            bool with_targets);

}  // namespace sgdrive::world_model
