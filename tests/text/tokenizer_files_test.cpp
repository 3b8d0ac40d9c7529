// Loading tokenizers from small files the test writes: tokenizer.json (merges as strings and as
// pairs) and vocab.json + merges.txt give the same tokenizer; malformed files give clear errors.
#include <gtest/gtest.h>

#include <filesystem>

#include "common/atomic_file.h"
#include "common/error.h"
#include "text/byte_level.h"
#include "text/hf_tokenizer_files.h"
#include "text/tokenizer.h"

namespace sgdrive {
namespace {

using json = nlohmann::json;
using Ids = std::vector<int32_t>;

// A tiny vocabulary: the 256 byte symbols, then five merges (ids 256-260).
const std::vector<std::pair<std::string, std::string>> kMerges = {
    {"h", "e"}, {"l", "l"}, {"he", "ll"}, {"hell", "o"}, {"\xC4\xA0", "w"}};  // "Ġ" "w"

json small_vocab() {
  json vocab = json::object();
  for (int id = 0; id < 256; ++id) vocab[byte_level_alphabet().utf8_of_id[id]] = id;
  for (size_t m = 0; m < kMerges.size(); ++m) vocab[kMerges[m].first + kMerges[m].second] = 256 + m;
  return vocab;
}

json small_tokenizer_json(bool merges_as_pairs) {
  json merges = json::array();
  for (const auto& [a, b] : kMerges) merges.push_back(merges_as_pairs ? json::array({a, b}) : json(a + " " + b));
  json split = {{"type", "Split"}, {"pattern", {{"Regex", PreTokenizer::hf_pattern()}}}, {"behavior", "Isolated"}, {"invert", false}};
  json byte_level = {{"type", "ByteLevel"}, {"add_prefix_space", false}, {"trim_offsets", false}, {"use_regex", false}};
  return {{"added_tokens", {{{"id", 261}, {"content", "<|end|>"}, {"special", true}},
                            {{"id", 262}, {"content", "<tool>"}, {"special", false}}}},
          {"normalizer", {{"type", "NFC"}}},
          {"pre_tokenizer", {{"type", "Sequence"}, {"pretokenizers", {split, byte_level}}}},
          {"decoder", byte_level},
          {"model", {{"type", "BPE"}, {"vocab", small_vocab()}, {"merges", merges}}}};
}

class TokenizerFiles : public ::testing::Test {
 protected:
  std::filesystem::path dir_;
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("sgdrive_tokenizer_files_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& content) {
    std::string path = (dir_ / name).string();
    write_file_atomic(path, content);
    return path;
  }
  // The error message of loading `file`, which must fail.
  std::string load_error(const json& file) {
    std::string path = write("tokenizer.json", file.dump());
    try {
      Tokenizer::from_tokenizer_json(path);
    } catch (const Error& e) {
      std::string message = e.what();
      EXPECT_NE(message.find(path), std::string::npos) << "the message does not name the file: " << message;
      return message;
    }
    ADD_FAILURE() << "loading succeeded";
    return "";
  }
};

// Hand-worked: "hello" -> h e l l o -> he, ll -> hell -> hello (id 259); " world" -> Ġw (260) o r l d,
// where byte b in 0x21-0x7E has id b - 0x21: o 78, r 81, l 75, d 67.
const Ids kHelloWorld = {259, 260, 78, 81, 75, 67};

TEST_F(TokenizerFiles, AllThreeFormsLoadTheSameTokenizer) {
  Tokenizer from_pairs = Tokenizer::from_tokenizer_json(write("pairs.json", small_tokenizer_json(true).dump()));
  Tokenizer from_strings = Tokenizer::from_tokenizer_json(write("strings.json", small_tokenizer_json(false).dump()));
  std::string merges_txt = "#version: 0.2\n";
  for (const auto& [a, b] : kMerges) merges_txt += a + " " + b + "\n";
  Tokenizer from_slow = Tokenizer::from_vocab_merges(write("vocab.json", small_vocab().dump()),
                                                     write("merges.txt", merges_txt),
                                                     {{"<|end|>", true}, {"<tool>", false}});
  for (const Tokenizer* t : {&from_pairs, &from_strings, &from_slow}) {
    EXPECT_EQ(t->vocab_size(), 263);
    EXPECT_EQ(t->encode("hello world"), kHelloWorld);
    EXPECT_EQ(t->encode("hello<|end|><tool>"), (Ids{259, 261, 262}));
    EXPECT_EQ(t->decode({259, 261, 262}, true), "hello<tool>");
    EXPECT_EQ(t->merges(), from_pairs.merges());
    EXPECT_EQ(t->added_tokens(), from_pairs.added_tokens());
  }
  // to_json writes the same file back (and HF's layout: vocab in id order).
  Tokenizer again = Tokenizer::from_json(json::parse(from_pairs.to_json().dump()), "round trip");
  EXPECT_EQ(again.encode("hello world"), kHelloWorld);
  EXPECT_EQ(again.to_json(), from_pairs.to_json());
  EXPECT_EQ(from_pairs.to_json()["model"]["vocab"].begin().key(), "!");
}

TEST_F(TokenizerFiles, AModelDirectoryLoadsItsTokenizerJson) {
  write("tokenizer.json", small_tokenizer_json(true).dump());
  EXPECT_EQ(Tokenizer::load(dir_.string()).encode("hello world"), kHelloWorld);
  std::filesystem::remove(dir_ / "tokenizer.json");
  try {
    Tokenizer::load(dir_.string());
    ADD_FAILURE() << "a directory without tokenizer.json loaded";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no tokenizer.json"), std::string::npos) << e.what();
  }
}

// tokenizer.json has ids 0-262; tokenizer_config.json and added_tokens.json list the same two added
// tokens and two more, which transformers appends (263, 264); the special-token names and the
// generation eos ids come from the files.
TEST_F(TokenizerFiles, AModelDirectorysOtherFilesAddTokensAndNameTheSpecialOnes) {
  write("tokenizer.json", small_tokenizer_json(true).dump());
  const json entry = {{"lstrip", false}, {"normalized", false}, {"rstrip", false}, {"single_word", false}};
  auto token = [&](const std::string& content, bool special) {
    json e = entry;
    e["content"] = content;
    e["special"] = special;
    return e;
  };
  write("tokenizer_config.json",
        json{{"added_tokens_decoder",
              {{"261", token("<|end|>", true)}, {"262", token("<tool>", false)}, {"263", token("<img>", true)}}},
             {"eos_token", "<|end|>"},
             {"pad_token", nullptr},
             {"additional_special_tokens", {"<img>"}}}
            .dump());
  write("added_tokens.json", json{{"<tool>", 262}, {"</img>", 264}}.dump());
  write("special_tokens_map.json", json{{"pad_token", {{"content", "<tool>"}}}, {"eos_token", "<img>"}}.dump());
  write("generation_config.json", json{{"eos_token_id", {261, 264}}}.dump());
  const ModelTokenizer m = load_model_tokenizer(dir_.string());
  EXPECT_EQ(m.tokenizer.vocab_size(), 265);
  EXPECT_EQ(m.tokenizer.encode("hello<img></img>"), (Ids{259, 263, 264}));
  EXPECT_EQ(m.special.eos, "<|end|>");  // tokenizer_config.json first, the map only fills gaps
  EXPECT_EQ(m.special.pad, "<tool>");
  EXPECT_EQ(m.special.bos, std::nullopt);
  EXPECT_EQ(m.special.additional, std::vector<std::string>{"<img>"});
  EXPECT_EQ(m.generation_eos_ids, (Ids{261, 264}));
  EXPECT_EQ(Tokenizer::load(dir_.string()).vocab_size(), 265);

  auto expect_error = [&](const std::string& file, const json& content, const std::string& words) {
    const std::string path = write(file, content.is_string() ? content.get<std::string>() : content.dump());
    try {
      load_model_tokenizer(dir_.string());
      ADD_FAILURE() << file << " " << content.dump() << " loaded";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  };
  expect_error("added_tokens.json", {{"<tool>", 263}}, "token '<tool>' has id 263, but 262 in tokenizer.json");
  expect_error("added_tokens.json", {{"<new>", 270}}, "the next free id is 264");
  write("added_tokens.json", "{}");
  expect_error("generation_config.json", {{"eos_token_id", 999}}, "999 is not a token id");
  expect_error("generation_config.json", "{", "invalid JSON");  // a string: the file's text
  std::filesystem::remove(dir_ / "generation_config.json");
  json lstrip = token("<x>", true);
  lstrip["lstrip"] = true;
  expect_error("tokenizer_config.json", {{"added_tokens_decoder", {{"263", lstrip}}}}, "lstrip = true is not supported");
  expect_error("tokenizer_config.json", {{"added_tokens_decoder", {{"x1", token("<x>", true)}}}}, "not a token id");
  write("tokenizer_config.json", json{{"eos_token", "<|missing|>"}}.dump());
  try {
    load_model_tokenizer(dir_.string());
    ADD_FAILURE() << "an eos token the tokenizer lacks loaded";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no token '<|missing|>'"), std::string::npos) << e.what();
  }
}

TEST_F(TokenizerFiles, BpeMergesLowestRankFirst) {
  Tokenizer t = Tokenizer::from_tokenizer_json(write("t.json", small_tokenizer_json(true).dump()));
  // "hhello": h h e l l o: (h,e) rank 0 at position 1 beats (h,h) which has no rank -> h hello.
  EXPECT_EQ(t.bpe("hhello"), (Ids{byte_level_alphabet().id_of_byte['h'], 259}));
  EXPECT_EQ(t.bpe("lll"), (Ids{257, 75}));  // leftmost occurrence first
}

TEST_F(TokenizerFiles, MalformedFilesGiveClearErrors) {
  auto contains = [](const std::string& message, const std::string& part) {
    return message.find(part) != std::string::npos;
  };
  json f = small_tokenizer_json(true);
  f["model"]["vocab"].erase("a");
  EXPECT_TRUE(contains(load_error(f), "260 vocabulary entries and 5 merges"));

  f = small_tokenizer_json(true);
  std::swap(f["model"]["vocab"]["a"], f["model"]["vocab"]["b"]);
  EXPECT_TRUE(contains(load_error(f), "expected the byte symbol"));

  f = small_tokenizer_json(true);
  f["model"]["merges"][1] = {"l", "o"};
  EXPECT_TRUE(contains(load_error(f), "merge 1 ('l' 'o') must produce id 257"));

  f = small_tokenizer_json(true);
  f["model"]["merges"][1] = {"l", "zz"};
  EXPECT_TRUE(contains(load_error(f), "not in the vocabulary"));

  f = small_tokenizer_json(false);
  f["model"]["merges"][0] = "he";
  EXPECT_TRUE(contains(load_error(f), "merge 'he' is not two tokens"));

  f = small_tokenizer_json(true);
  f["added_tokens"][1]["id"] = 270;
  EXPECT_TRUE(contains(load_error(f), "has id 270, expected 262"));

  f = small_tokenizer_json(true);
  f["pre_tokenizer"]["pretokenizers"][0]["pattern"]["Regex"] = "\\s+";
  EXPECT_TRUE(contains(load_error(f), "pre_tokenizer must be Qwen2's"));

  f = small_tokenizer_json(true);
  f["model"].erase("merges");
  EXPECT_TRUE(contains(load_error(f), "missing field 'merges'"));

  f = small_tokenizer_json(true);
  f["model"]["vocab"]["a"] = "x";
  EXPECT_TRUE(contains(load_error(f), "must be an integer"));

  f = small_tokenizer_json(true);
  f["normalizer"] = nullptr;
  EXPECT_TRUE(contains(load_error(f), "normalizer must be"));

  std::string bad_json = write("bad.json", "{\"model\": ");
  EXPECT_THROW(Tokenizer::from_tokenizer_json(bad_json), Error);
  std::string merges_path = write("merges.txt", "#version: 0.2\nh e\nl l\nhe ll\nhell o\nĠw\n");
  try {
    Tokenizer::from_vocab_merges(write("vocab.json", small_vocab().dump()), merges_path);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_TRUE(contains(e.what(), merges_path + ": line 6")) << e.what();
  }
  EXPECT_THROW(Tokenizer::load((dir_ / "missing.json").string()), Error);
}

TEST(TokenizerPresets, UnknownPresetNamesThePresets) {
  try {
    Tokenizer::preset("nope");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown tokenizer preset 'nope'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace sgdrive
