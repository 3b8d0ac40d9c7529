// The token layout of an SGDrive prompt with random content, for the benches that run the network
// on random weights (`sgdrive bench plan`, `sgdrive bench train`): what matters there is where the
// image rows, the query blocks and the text sit, not which ids the text holds.
#pragma once

#include <cstdint>
#include <vector>

#include "model/world_model/world_model_config.h"

namespace sgdrive {

// The special ids of the synthetic prompt: the top of the vocabulary (with random weights every id
// costs the same); text and delimiters are drawn below them.
struct PromptIds {
  int64_t image_context, world, dream, text_end;
  explicit PromptIds(int64_t vocab) : image_context(vocab - 1), world(vocab - 2), dream(vocab - 3), text_end(vocab - 3) {}
};

// A prompt in the §2.5 / §4.1 layout, where `text_tokens` counts every token that is neither an
// image row nor a query (text and delimiters alike): text, per frame
// <img> IMG_CONTEXT × image_tokens </img>, <world> occ agent goal </world>, <dream> occ_f agent_f
// </dream>, then the 5-token assistant header (<|im_end|> \n <|im_start|> assistant \n).
std::vector<int64_t> synthetic_prompt(int frames, int64_t image_tokens, const QueryCounts& queries,
                                      int text_tokens, const PromptIds& special, uint64_t seed);

}  // namespace sgdrive
