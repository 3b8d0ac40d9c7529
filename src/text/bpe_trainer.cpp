#include "text/bpe_trainer.h"

#include <algorithm>
#include <map>
#include <unordered_map>
#include <unordered_set>

#include "common/error.h"
#include "text/byte_level.h"
#include "text/unicode.h"

namespace sgdrive {
namespace {

struct Word {
  std::vector<int32_t> ids;
  int64_t count = 0;
};

uint64_t pair_key(int32_t left, int32_t right) { return uint64_t(uint32_t(left)) << 32 | uint32_t(right); }

// The distinct pre-tokens of the corpus with their counts, in byte order (so that nothing depends
// on hash order).
std::vector<Word> count_words(std::string_view corpus, const Tokenizer& splitter) {
  size_t bad = find_invalid_utf8(corpus);
  require(bad == std::string::npos, "BPE corpus: not valid UTF-8 at byte {}", bad);
  std::string text = nfc(corpus);
  std::map<std::string_view, int64_t> counts;
  for (const auto& [segment, added_id] : splitter.split_added(text))
    if (added_id < 0)
      for (std::string_view piece : splitter.pre_tokenizer().split(segment)) ++counts[piece];
  const ByteLevelAlphabet& alphabet = byte_level_alphabet();
  std::vector<Word> words;
  for (const auto& [piece, count] : counts) {
    Word w;
    for (char c : piece) w.ids.push_back(alphabet.id_of_byte[uint8_t(c)]);
    w.count = count;
    if (w.ids.size() > 1) words.push_back(std::move(w));
  }
  return words;
}

// Merges every non-overlapping occurrence of (left, right), left to right.
void apply_merge(Word& word, int32_t left, int32_t right, int32_t merged) {
  std::vector<int32_t>& ids = word.ids;
  size_t out = 0;
  for (size_t i = 0; i < ids.size(); ++i) {
    if (i + 1 < ids.size() && ids[i] == left && ids[i + 1] == right) {
      ids[out++] = merged;
      ++i;
    } else {
      ids[out++] = ids[i];
    }
  }
  ids.resize(out);
}

}  // namespace

Tokenizer train_bpe(std::string_view corpus, const BpeTrainerOptions& options) {
  int64_t merges_wanted = int64_t(options.vocab_size) - 256 - int64_t(options.added_tokens.size());
  require(merges_wanted >= 0, "BPE trainer: vocab_size {} is smaller than 256 byte symbols + {} added tokens",
          options.vocab_size, options.added_tokens.size());
  std::vector<Word> words = count_words(corpus, Tokenizer::from_merges({}, options.added_tokens));

  std::vector<std::string> bytes_of(256);  // token id -> its bytes, for tie-breaking and uniqueness
  for (int id = 0; id < 256; ++id) bytes_of[id] = std::string(1, char(byte_level_alphabet().byte_of_id[id]));
  std::unordered_set<std::string> tokens(bytes_of.begin(), bytes_of.end());
  std::vector<std::pair<int32_t, int32_t>> merges;
  while (int64_t(merges.size()) < merges_wanted) {
    std::unordered_map<uint64_t, int64_t> pair_counts;
    for (const Word& w : words)
      for (size_t i = 0; i + 1 < w.ids.size(); ++i) pair_counts[pair_key(w.ids[i], w.ids[i + 1])] += w.count;
    bool found = false;
    int32_t best_left = 0, best_right = 0;
    int64_t best_count = 0;
    for (const auto& [key, count] : pair_counts) {
      int32_t left = int32_t(key >> 32), right = int32_t(key & 0xFFFFFFFFu);
      if (tokens.count(bytes_of[left] + bytes_of[right])) continue;
      bool better = count > best_count ||
                    (count == best_count && std::tie(bytes_of[left], bytes_of[right]) <
                                                std::tie(bytes_of[best_left], bytes_of[best_right]));
      if (!found || better) found = true, best_left = left, best_right = right, best_count = count;
    }
    require(found, "BPE trainer: the corpus allows only {} merges, vocab_size {} needs {}", merges.size(),
            options.vocab_size, merges_wanted);
    int32_t merged = 256 + int32_t(merges.size());
    merges.push_back({best_left, best_right});
    bytes_of.push_back(bytes_of[best_left] + bytes_of[best_right]);
    tokens.insert(bytes_of.back());
    for (Word& w : words) apply_merge(w, best_left, best_right, merged);
  }
  return Tokenizer::from_merges(merges, options.added_tokens, "BPE trainer");
}

}  // namespace sgdrive
