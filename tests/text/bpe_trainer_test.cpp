// The BPE trainer on hand-worked corpora, and the committed tiny tokenizer it produced.
#include <gtest/gtest.h>

#include "common/atomic_file.h"
#include "common/error.h"
#include "text/bpe_trainer.h"
#include "text/byte_level.h"
#include "text/chat_template.h"

namespace sgdrive {
namespace {

using Pair = std::pair<std::string, std::string>;

// Merges as byte strings, for readable expectations.
std::vector<Pair> merge_strings(const Tokenizer& t) {
  std::vector<std::string> bytes;
  for (int id = 0; id < 256; ++id) bytes.push_back(std::string(1, char(byte_level_alphabet().byte_of_id[id])));
  std::vector<Pair> out;
  for (const auto& [l, r] : t.merges()) {
    out.push_back({bytes[l], bytes[r]});
    bytes.push_back(bytes[l] + bytes[r]);
  }
  return out;
}

TEST(BpeTrainer, LearnsTheHandWorkedMerges) {
  // One pre-token "aaabdaaabac". Counts, by hand:
  //  1. aa:4 (a a a -> aa a twice)           -> aa a b d aa a b a c
  //  2. (aa,a):2 and (a,b):2 tie; "a" < "aa" -> (a,b): aa ab d aa ab a c
  //  3. (aa,ab):2                            -> aaab d aaab a c
  //  4. all pairs 1; smallest left "a"       -> (a,c): aaab d aaab ac
  //  5. (aaab,ac) and (aaab,d): right "ac" < "d"
  BpeTrainerOptions options;
  options.vocab_size = 256 + 5;
  Tokenizer t = train_bpe("aaabdaaabac", options);
  EXPECT_EQ(merge_strings(t), (std::vector<Pair>{{"a", "a"}, {"a", "b"}, {"aa", "ab"}, {"a", "c"}, {"aaab", "ac"}}));
  EXPECT_EQ(t.vocab_size(), 261);
  EXPECT_EQ(t.encode("aaabdaaabac"), (std::vector<int32_t>{258, byte_level_alphabet().id_of_byte['d'], 260}));
}

TEST(BpeTrainer, CountsOverPreTokensAndSkipsAddedTokens) {
  // Pre-tokens "ab", "ab" with "<x>" cut out: the only pair is (a,b) (count 2). Without the cut the
  // regex would give "<", "x", ">ab" and a pair (>,a) to learn.
  BpeTrainerOptions options;
  options.added_tokens = {{"<x>", true}};
  options.vocab_size = 256 + 1 + 1;
  Tokenizer t = train_bpe("ab<x>ab", options);
  EXPECT_EQ(merge_strings(t), (std::vector<Pair>{{"a", "b"}}));
  EXPECT_EQ(t.encode("ab<x>"), (std::vector<int32_t>{256, 257}));
  options.vocab_size = 256 + 2 + 1;
  try {
    train_bpe("ab<x>ab", options);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("allows only 1 merges"), std::string::npos) << e.what();
  }
  // Pairs never span pre-tokens: "ab ab ab" is "ab", " ab", " ab", so (b, space) is never counted;
  // after (a,b) (count 3) comes (space, ab) (count 2).
  options.added_tokens = {};
  options.vocab_size = 256 + 2;
  EXPECT_EQ(merge_strings(train_bpe("ab ab ab", options)), (std::vector<Pair>{{"a", "b"}, {" ", "ab"}}));
}

TEST(BpeTrainer, IsDeterministic) {
  BpeTrainerOptions options;
  options.vocab_size = 290;
  std::string corpus = "the quick brown fox jumps over the lazy dog; the dog sleeps. 3.14 -t-0: (+1.23, -0.45, 0.0)";
  EXPECT_EQ(train_bpe(corpus, options).to_json(), train_bpe(corpus, options).to_json());
}

TEST(TinyTokenizer, HasTheTinyLayoutAndRoundTripsItsCorpus) {
  Tokenizer t = Tokenizer::preset("tiny");
  EXPECT_EQ(t.vocab_size(), 2048);
  ASSERT_EQ(t.added_tokens().size(), 37u);
  for (size_t i = 0; i < 31; ++i) EXPECT_EQ(t.added_tokens()[i], internvl3_added_tokens()[i]) << i;
  for (size_t i = 0; i < 6; ++i) EXPECT_EQ(t.added_tokens()[31 + i], (AddedToken{sgdrive_added_tokens()[i], true}));
  EXPECT_EQ(t.base_vocab_size(), 2048 - 37);
  EXPECT_EQ(t.token_to_id("<IMG_CONTEXT>"), 2011 + 24);
  std::string corpus = read_file(std::string(SGDRIVE_SOURCE_DIR) + "/tests/text/tiny_corpus_sample.txt");
  std::vector<int32_t> ids = t.encode(corpus);
  EXPECT_EQ(t.decode(ids), corpus);
  // In-domain text compresses well (English bytes per token; a byte-level tokenizer would give 1).
  EXPECT_LT(ids.size() * 3, corpus.size());
  // Out-of-domain text still round-trips through the byte symbols.
  std::string other = "日本語 🦙 Ωmega\t\r\n  x";
  EXPECT_EQ(t.decode(t.encode(other)), other);
  std::string prompt = build_chat_prompt({internvl_system_prompt(), {}, "Where next?", {2}}, 16);
  EXPECT_EQ(t.decode(t.encode(prompt)), prompt);
}

}  // namespace
}  // namespace sgdrive
