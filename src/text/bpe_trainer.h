// A byte-level BPE trainer producing tokenizers in the Qwen2 layout (docs/reference/internvl3.md §8.1): the
// tiny model's tokenizer (configs/tokenizer/tiny.json) is trained with it on the project's own text.
#pragma once

#include <string_view>
#include <vector>

#include "text/tokenizer.h"

namespace sgdrive {

struct BpeTrainerOptions {
  int vocab_size = 2048;                  // every id: 256 byte symbols + merges + added tokens
  std::vector<AddedToken> added_tokens;   // ids after the merges, in this order; never learned from
};

// Deterministic: the corpus is NFC-normalised, cut at added tokens and pre-tokenized with the
// Qwen2 regex (§8.4); then, repeatedly, the adjacent pair with the highest count over all
// pre-tokens is merged — ties go to the pair whose left token's bytes, then right token's bytes,
// sort first. A pair whose concatenation is already a token (reachable by another split) is never
// merged, which keeps "merge m makes id 256 + m". Fails when the corpus runs out of pairs.
Tokenizer train_bpe(std::string_view corpus, const BpeTrainerOptions& options);

}  // namespace sgdrive
