// The Qwen2 / InternVL3 tokenizer on the real Qwen2.5 vocabulary: every reference vector of
// docs/reference/internvl3.md §9, decoding, added tokens, the §8.1 invariants, and the chat template bytes.
#include <gtest/gtest.h>

#include <chrono>
#include <iostream>

#include "common/error.h"
#include "test_data.h"
#include "text/byte_level.h"
#include "text/chat_template.h"
#include "text/unicode.h"

namespace sgdrive {
namespace {

using testing::internvl3_tokenizer;
using testing::kFetchHint;
using Ids = std::vector<int32_t>;

#define REQUIRE_QWEN(tok)                  \
  const Tokenizer* tok = internvl3_tokenizer(); \
  ASSERT_NE(tok, nullptr) << kFetchHint << " (looked for " << testing::qwen3_tokenizer_json_path() << ")"

// §9.2, verbatim.
const char* kVectors92 = R"json(
[
  {"text": "Hello world", "ids": [9707, 1879]},
  {"text": " Hello world", "ids": [21927, 1879]},
  {"text": "Hello, world! How are you?", "ids": [9707, 11, 1879, 0, 2585, 525, 498, 30]},
  {"text": "The quick brown fox jumps over the lazy dog.", "ids": [785, 3974, 13876, 38835, 34208, 916, 279, 15678, 5562, 13]},
  {"text": "你好，世界", "ids": [108386, 3837, 99489]},
  {"text": "我想在apple工作", "ids": [104100, 18493, 22377, 99257]},
  {"text": "今天天气很好。", "ids": [100644, 104307, 101243, 1773]},
  {"text": "日本語のテキスト", "ids": [101059, 102819, 15767, 56833, 61803, 70534]},
  {"text": "Привет, мир", "ids": [53645, 26991, 8178, 11, 137144]},
  {"text": "😀", "ids": [141334]},
  {"text": "👍🏽", "ids": [144349, 145375]},
  {"text": "🇨🇳", "ids": [145793, 145754]},
  {"text": "👨\u200d👩\u200d👧\u200d👦 family", "ids": [145367, 378, 235, 145233, 378, 235, 145665, 378, 235, 145988, 2997]},
  {"text": "🦙🦙", "ids": [149955, 149955]},
  {"text": "12345678901234567890", "ids": [16, 17, 18, 19, 20, 21, 22, 23, 24, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 15]},
  {"text": "3.14159265358979", "ids": [18, 13, 16, 19, 16, 20, 24, 17, 21, 20, 18, 20, 23, 24, 22, 24]},
  {"text": "1,000,000 and 2024-06-01", "ids": [16, 11, 15, 15, 15, 11, 15, 15, 15, 323, 220, 17, 15, 17, 19, 12, 15, 21, 12, 15, 16]},
  {"text": "def foo(x):\n    return x  +  1\n\n\n\tpass", "ids": [750, 15229, 2075, 982, 262, 470, 856, 220, 488, 220, 220, 16, 1406, 41431]},
  {"text": "int main() {\n\treturn 0;\n}\n", "ids": [396, 1887, 368, 341, 853, 220, 15, 280, 532]},
  {"text": "a  b   c    d", "ids": [64, 220, 293, 256, 272, 262, 294]},
  {"text": "   leading and trailing   ", "ids": [256, 6388, 323, 27748, 262]},
  {"text": "line1\r\nline2\rline3\n", "ids": [1056, 16, 319, 1056, 17, 201, 1056, 18, 198]},
  {"text": "I'm you're they'LL it'S", "ids": [40, 2776, 498, 2299, 807, 6, 4086, 432, 13272]},
  {"text": "café naïve Ωmega ß", "ids": [924, 58858, 94880, 586, 7851, 102, 42510, 1683, 253]},
  {"text": "e\u0301 (decomposed e-acute)", "ids": [963, 320, 450, 92734, 384, 12, 31490, 8]},
  {"text": "<|im_start|>user\nhi<|im_end|>\n", "ids": [151644, 872, 198, 6023, 151645, 198]},
  {"text": "<img><IMG_CONTEXT><IMG_CONTEXT></img>", "ids": [151665, 151667, 151667, 151666]},
  {"text": "<ref>cat</ref><box>[[1,2,3,4]]</box>", "ids": [151670, 4616, 151671, 151672, 15505, 16, 11, 17, 11, 18, 11, 19, 5053, 151673]},
  {"text": "<quad>x</quad><|endoftext|>", "ids": [151668, 87, 151669, 151643]},
  {"text": "<tool_call><|fim_prefix|><|object_ref_start|><|vision_pad|>", "ids": [151657, 151659, 151646, 151654]},
  {"text": "<|im_start|>system\n你是书生·万象，英文名是InternVL，是由上海人工智能实验室、清华大学及多家合作单位联合开发的多模态大语言模型。<|im_end|>\n<|im_start|>user\n<img><IMG_CONTEXT></img>\nWhat is in the image?<|im_end|>\n<|im_start|>assistant\n", "ids": [151644, 8948, 198, 105043, 90286, 21287, 13935, 116669, 3837, 105205, 13072, 20412, 67916, 30698, 3837, 104625, 100633, 104455, 104800, 5373, 109065, 81217, 104581, 99721, 75317, 101101, 100013, 9370, 42140, 53772, 35243, 26288, 102064, 104949, 1773, 151645, 198, 151644, 872, 198, 151665, 151667, 151666, 198, 3838, 374, 304, 279, 2168, 30, 151645, 198, 151644, 77091, 198]},
  {"text": "<|im_start|>system\n你是书生·万象，英文名是InternVL，是由上海人工智能实验室、清华大学及多家合作单位联合开发的多模态大语言模型。<|im_end|>\n<|im_start|>user\n<image>\nDescribe this image.<|im_end|>\n<|im_start|>assistant\n", "ids": [151644, 8948, 198, 105043, 90286, 21287, 13935, 116669, 3837, 105205, 13072, 20412, 67916, 30698, 3837, 104625, 100633, 104455, 104800, 5373, 109065, 81217, 104581, 99721, 75317, 101101, 100013, 9370, 42140, 53772, 35243, 26288, 102064, 104949, 1773, 151645, 198, 151644, 872, 198, 27, 1805, 397, 74785, 419, 2168, 13, 151645, 198, 151644, 77091, 198]}
]
)json";

struct Case {
  std::string text;
  Ids ids;
};

std::vector<Case> cases_92() {
  std::vector<Case> out;
  for (const auto& v : nlohmann::json::parse(kVectors92)) out.push_back({v["text"], v["ids"].get<Ids>()});
  return out;
}

// §9.1, the llama.cpp Qwen2 vectors.
const std::vector<Case> kCases91 = {
    {"Hello world", {9707, 1879}},
    {" Hello world", {21927, 1879}},
    {"Hello World", {9707, 4337}},
    {" Hello, world!", {21927, 11, 1879, 0}},
    {" this is 🦙.cpp", {419, 374, 11162, 99, 247, 13, 10821}},
    {"   Hello", {256, 21927}},
    {"    Hello\n    Hello", {262, 21927, 198, 262, 21927}},
    {"\n =", {198, 284}},
    {"' era", {6, 11385}},
    {"ied 4 ½ months", {1122, 220, 19, 220, 26062, 3951}},
    {"Hello, y'all! How are you 😁 ?我想在apple工作1314151天～",
     {9707, 11, 379, 64848, 0, 2585, 525, 498, 26525, 223, 937, 104100, 18493, 22377, 99257, 16, 18, 16, 19, 16, 20, 16,
      35727, 21216}},
    {"333333333", Ids(9, 18)},
    {"\n\n\n", {1406}},
    {"\t\n", {1572}},
};

TEST(QwenTokenizer, LlamaCppVectors) {
  REQUIRE_QWEN(tok);
  for (const Case& c : kCases91) EXPECT_EQ(tok->encode(c.text), c.ids) << nlohmann::json(c.text).dump();
}

TEST(QwenTokenizer, GeneratedVectors) {
  REQUIRE_QWEN(tok);
  std::vector<Case> cases = cases_92();
  ASSERT_EQ(cases.size(), 32u);
  for (const Case& c : cases) EXPECT_EQ(tok->encode(c.text), c.ids) << nlohmann::json(c.text).dump();
}

TEST(QwenTokenizer, DecodeRoundTripsExceptDecomposedInput) {
  REQUIRE_QWEN(tok);
  for (const Case& c : cases_92()) {
    std::string decoded = tok->decode(c.ids);
    if (c.text.rfind("e\u0301", 0) == 0) {
      EXPECT_NE(decoded, c.text);  // §9.2 note: decode(encode(x)) = NFC(x)
      EXPECT_EQ(decoded, "\u00e9 (decomposed e-acute)");
    } else {
      EXPECT_EQ(decoded, c.text);
    }
  }
  for (const Case& c : kCases91) EXPECT_EQ(tok->decode(c.ids), c.text);
}

TEST(QwenTokenizer, SkipSpecialTokensDropsOnlySpecialOnes) {
  REQUIRE_QWEN(tok);
  EXPECT_EQ(tok->decode({151644, 872, 198, 6023, 151645, 198}, true), "user\nhi\n");
  // <tool_call> and <|fim_prefix|> are added but not special (§8.2): kept.
  EXPECT_EQ(tok->decode({151657, 151659, 151646, 151654}, true), "<tool_call><|fim_prefix|>");
  EXPECT_EQ(tok->decode({151665, 151667, 151666}, false), "<img><IMG_CONTEXT></img>");
  EXPECT_EQ(tok->decode({151665, 151667, 151666}, true), "");
}

TEST(QwenTokenizer, InvalidBytesDecodeToReplacementCharacters) {
  REQUIRE_QWEN(tok);
  const ByteLevelAlphabet& a = byte_level_alphabet();
  const std::string fffd = "\uFFFD";
  EXPECT_EQ(tok->decode({a.id_of_byte[0xFF]}), fffd);
  EXPECT_EQ(tok->decode({a.id_of_byte[0xF0], a.id_of_byte[0x9F]}), fffd);  // truncated 🦙
  EXPECT_EQ(tok->decode({11162}), " " + fffd);  // " 🦙" is 11162 99 247: the first token alone
  EXPECT_EQ(tok->decode({11162, 99, 247}), " 🦙");
  // A skipped special token joins the bytes around it (HF's decode skips before joining).
  EXPECT_EQ(tok->decode({11162, 151644, 99, 247}, true), " 🦙");
  EXPECT_EQ(tok->decode({11162, 151644, 99, 247}, false), " " + fffd + "<|im_start|>" + fffd + fffd);
  EXPECT_THROW(tok->decode({151674}), Error);
  EXPECT_THROW(tok->decode({-1}), Error);
}

TEST(QwenTokenizer, InvalidUtf8InputIsRejected) {
  REQUIRE_QWEN(tok);
  try {
    tok->encode("ok\xFF");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not valid UTF-8 (byte 2"), std::string::npos) << e.what();
  }
}

TEST(QwenTokenizer, AddedTokensSplitLongestFirstWithoutStripping) {
  REQUIRE_QWEN(tok);
  // No whitespace stripping around added tokens: " <|im_end|> " keeps both spaces.
  EXPECT_EQ(tok->encode(" <|im_end|> "), (Ids{220, 151645, 220}));
  // A literal <image> is text (§7), and a near-miss of an added token is text too.
  EXPECT_EQ(tok->encode("<image>"), (Ids{27, 1805, 29}));
  for (int32_t id : tok->encode("<|im_start|<img</img <IMG_CONTEXT"))  // near misses
    EXPECT_LT(id, tok->base_vocab_size());
  Tokenizer t = *tok;
  EXPECT_EQ(t.add_special_tokens(sgdrive_added_tokens()), 6);
  EXPECT_EQ(t.add_special_tokens({"<world>", "<|im_end|>"}), 0);  // already there
  EXPECT_EQ(t.vocab_size(), 151680);
  EXPECT_EQ(t.token_to_id("<WORLD TOKEN>"), 151674);
  EXPECT_EQ(t.token_to_id("</dream>"), 151679);
  EXPECT_EQ(t.encode("<world><WORLD TOKEN><WORLD TOKEN></world>\n<dream><DREAM TOKEN></dream>"),
            (Ids{151675, 151674, 151674, 151676, 198, 151678, 151677, 151679}));
  // Longest match: with both "<ab" and "<abc" added, "<abcd" takes "<abc".
  EXPECT_EQ(t.add_special_tokens({"<ab", "<abc"}), 2);
  EXPECT_EQ(t.encode("<abcd")[0], 151681);
  EXPECT_EQ(t.encode("<abd")[0], 151680);
  EXPECT_EQ(t.decode(t.encode("x<WORLD TOKEN>y"), true), "xy");
}

TEST(QwenTokenizer, VocabularyInvariants) {
  REQUIRE_QWEN(tok);
  EXPECT_EQ(tok->base_vocab_size(), 151643);
  EXPECT_EQ(tok->merges().size(), 151387u);
  EXPECT_EQ(tok->vocab_size(), 151674);  // len(tokenizer) = LLM vocab rows (§8.2)
  // The file's added tokens 151643-151664 are Qwen2.5's, the same as InternVL3's first 22.
  const auto& file_added = testing::qwen_fixture().file_added;
  ASSERT_EQ(file_added.size(), 26u);
  for (size_t i = 0; i < 22; ++i) EXPECT_EQ(file_added[i], internvl3_added_tokens()[i]) << i;
  EXPECT_EQ(file_added[24].content, "<think>");
  EXPECT_EQ(tok->token_to_id("<|im_end|>"), 151645);
  EXPECT_EQ(tok->token_to_id("<IMG_CONTEXT>"), 151667);
  EXPECT_EQ(tok->token_to_id("\xC4\xA0world"), 1879);  // "Ġworld"
  EXPECT_EQ(tok->id_to_token(1879), "\xC4\xA0world");
  EXPECT_EQ(tok->id_to_token(151673), "</box>");
  EXPECT_EQ(tok->id_to_token(220), "\xC4\xA0");
  EXPECT_FALSE(tok->token_to_id("no such token").has_value());
  size_t longest = 0;  // §8.1: the longest token is 128 symbols
  for (int32_t id = 0; id < tok->base_vocab_size(); ++id) {
    std::string s = tok->id_to_token(id);
    size_t symbols = 0;
    for (char c : s) symbols += (uint8_t(c) & 0xC0) != 0x80;
    longest = std::max(longest, symbols);
  }
  EXPECT_EQ(longest, 128u);
}

TEST(QwenTokenizer, ImageBlockOf256Tokens) {
  REQUIRE_QWEN(tok);
  Ids expected = {151665};
  expected.insert(expected.end(), 256, 151667);
  expected.push_back(151666);
  EXPECT_EQ(tok->encode(image_token_block(256)), expected);
}

TEST(ChatTemplate, PromptBytesAndIdsOfTheSpecExamples) {
  REQUIRE_QWEN(tok);
  std::vector<Case> cases = cases_92();
  const Case& with_image = cases[30];
  const Case& literal_image = cases[31];
  ChatPrompt p;
  p.question = "What is in the image?";
  p.image_tiles = {1};
  std::string text = build_chat_prompt(p, 1);  // one tile of one token: "<img><IMG_CONTEXT></img>\n" prepended
  EXPECT_EQ(text, with_image.text);
  EXPECT_EQ(tok->encode(text), with_image.ids);
  ChatPrompt q;
  q.question = "<image>\nDescribe this image.";  // no images: the placeholder stays literal text
  EXPECT_EQ(build_chat_prompt(q, 256), literal_image.text);
  EXPECT_EQ(tok->encode(build_chat_prompt(q, 256)), literal_image.ids);
}

// Random words: nearly every pre-token is new, so this measures the BPE itself, not the cache.
std::string random_words(size_t count) {
  const std::vector<std::string> alphabet = {"a", "e", "i", "o", "u", "n", "s", "t", "r", "l", "th", "ing",
                                             "é", "ß", "世", "界", "7", ".", ",", "\n"};
  uint64_t state = 12345;
  auto next = [&] { return (state = state * 6364136223846793005ull + 1442695040888963407ull) >> 33; };
  std::string text;
  for (size_t w = 0; w < count; ++w) {
    text += ' ';
    for (uint64_t k = 0, n = 2 + next() % 8; k < n; ++k) text += alphabet[next() % alphabet.size()];
  }
  return text;
}

void time_encode(const Tokenizer& tok, const std::string& text, const char* what) {
  Tokenizer fresh = tok;  // a copy starts with an empty cache
  auto start = std::chrono::steady_clock::now();
  Ids ids = fresh.encode(text);
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::cout << "encode " << what << ": " << text.size() / 1e6 << " MB -> " << ids.size() << " tokens in " << seconds
            << " s = " << ids.size() / seconds / 1e6 << " M tokens/s (one thread)\n";
  EXPECT_EQ(fresh.decode(ids), nfc(text));
  EXPECT_EQ(fresh.encode(text), ids);  // now from the cache: the same ids
}

TEST(QwenTokenizer, EncodesLongTextFastAndConsistently) {
  REQUIRE_QWEN(tok);
  std::string repeated;
  for (int i = 0; i < 300; ++i)
    for (const Case& c : cases_92()) repeated += c.text + " ";
  time_encode(*tok, repeated, "§9.2 vectors x 300");
  time_encode(*tok, random_words(100000), "random words");
}

}  // namespace
}  // namespace sgdrive
