// The Qwen2 byte-level BPE tokenizer with InternVL3's added tokens (docs/reference/internvl3.md §8), torch-free.
//
//   Tokenizer tok = Tokenizer::load("tokenizer.json");   // or Tokenizer::load("tiny"), a preset
//   std::vector<int32_t> ids = tok.encode("Hello world");  // [9707, 1879]
//   std::string text = tok.decode(ids);
//
// Id layout (the §8.1 invariants, checked on load): ids 0-255 are the byte symbols in
// bytes_to_unicode order, merge number m produces id 256 + m, then the added tokens follow in id
// order. Encoding therefore works on ids only: a (left, right) -> rank table, new id = 256 + rank.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "text/pre_tokenizer.h"

namespace sgdrive {

// A token matched verbatim before pre-tokenization (§8.2: no lstrip / rstrip / single_word, not
// normalised). `special` ones are dropped by decode(..., skip_special_tokens = true).
struct AddedToken {
  std::string content;
  bool special = true;
  bool operator==(const AddedToken& o) const { return content == o.content && special == o.special; }
};

// InternVL3's 31 added tokens, ids 151643-151673 of its tokenizer (§8.2), in id order.
const std::vector<AddedToken>& internvl3_added_tokens();
// The 6 tokens SGDrive adds (docs/reference/sgdrive.md §3), in the order it adds them.
const std::vector<std::string>& sgdrive_added_tokens();

class Tokenizer {
 public:
  // An HF fast-tokenizer file (tokenizer.json): model.vocab, model.merges ("A B" strings or
  // ["A", "B"] pairs), added_tokens. The pipeline must be Qwen2's (NFC, the §8.4 split regex,
  // ByteLevel) — anything else is rejected rather than tokenized differently.
  static Tokenizer from_tokenizer_json(const std::string& path);
  static Tokenizer from_json(const nlohmann::json& json, const std::string& where);
  // The slow-tokenizer files: vocab.json (string -> id) and merges.txt (optional "#version" line,
  // then "A B" per line), plus the added tokens (ids follow the vocabulary).
  static Tokenizer from_vocab_merges(const std::string& vocab_path, const std::string& merges_path,
                                     const std::vector<AddedToken>& added_tokens = {});
  // The merges (left, right) of ids, in rank order; ids 256 + m must be their concatenations.
  static Tokenizer from_merges(const std::vector<std::pair<int32_t, int32_t>>& merges,
                               const std::vector<AddedToken>& added_tokens, const std::string& where = "merges");
  // A preset shipped in configs/tokenizer/<name>.json (compiled into the binary): "tiny".
  static Tokenizer preset(const std::string& name);
  static std::vector<std::string> preset_names();
  // A preset name, a path to a tokenizer.json, or a Hugging Face model directory holding one.
  static Tokenizer load(const std::string& name_or_path);

  // §8.3. Invalid UTF-8 is rejected (Error naming the byte offset): Python's str cannot hold it,
  // so no reference behaviour exists to reproduce. Nothing is prepended or appended (no BOS/EOS).
  // Thread-safe; pre-token results are cached per instance behind a shared mutex.
  std::vector<int32_t> encode(std::string_view text) const;
  // §8.6: byte runs are UTF-8-decoded with replacement (U+FFFD per ill-formed subpart).
  std::string decode(const std::vector<int32_t>& ids, bool skip_special_tokens = false) const;

  // Appends the strings that are not already tokens as special added tokens (ids vocab_size(),
  // vocab_size() + 1, ...), like HF's add_special_tokens. Returns how many were added.
  int add_special_tokens(const std::vector<std::string>& contents);
  // Replaces every added token: ids base_vocab_size(), base_vocab_size() + 1, ... in list order.
  void set_added_tokens(const std::vector<AddedToken>& tokens);

  std::optional<int32_t> token_to_id(const std::string& token) const;  // vocab string or added content
  std::string id_to_token(int32_t id) const;  // byte-level string ("Ġworld") or added content
  int32_t vocab_size() const { return base_vocab_size() + int32_t(added_.size()); }  // len(tokenizer)
  int32_t base_vocab_size() const { return 256 + int32_t(merges_.size()); }
  const std::vector<AddedToken>& added_tokens() const { return added_; }
  const std::vector<std::pair<int32_t, int32_t>>& merges() const { return merges_; }

  // The HF tokenizer.json form (vocab in id order, merges as pairs); from_json reads it back.
  nlohmann::ordered_json to_json() const;

  // NFC text cut at added tokens (§8.3: leftmost, then longest match): each piece with its added
  // token id, or -1 for ordinary text. encode() and the BPE trainer share it.
  std::vector<std::pair<std::string_view, int32_t>> split_added(std::string_view text) const;
  const PreTokenizer& pre_tokenizer() const { return pre_tokenizer_; }

  // For tests: the BPE of one pre-token's bytes, bypassing the cache.
  std::vector<int32_t> bpe(std::string_view bytes) const;

 private:
  Tokenizer() = default;
  void add_merge(int32_t left, int32_t right, const std::string& where);
  std::optional<int32_t> match_added(std::string_view text, size_t at, size_t& length) const;
  void encode_ordinary(std::string_view text, std::vector<int32_t>& ids) const;

  // Per-instance cache of pre-token -> ids. A copy starts empty; it is bounded (cleared when full).
  struct Cache;
  struct CachePtr {
    std::unique_ptr<Cache> cache;
    CachePtr();
    CachePtr(const CachePtr&);
    CachePtr(CachePtr&&) noexcept;
    CachePtr& operator=(const CachePtr&);
    CachePtr& operator=(CachePtr&&) noexcept;
    ~CachePtr();
  };

  std::vector<std::string> token_strings_;  // id -> byte-level string, for the base vocabulary
  std::vector<std::string> token_bytes_;    // id -> raw bytes, for the base vocabulary
  std::unordered_map<std::string, int32_t> vocab_;
  std::vector<std::pair<int32_t, int32_t>> merges_;
  std::unordered_map<uint64_t, int32_t> merge_rank_;  // (left << 32 | right) -> rank
  std::vector<AddedToken> added_;
  std::unordered_map<std::string, int32_t> added_ids_;
  bool added_first_byte_[256] = {};  // fast rejection while scanning for added tokens
  PreTokenizer pre_tokenizer_;
  CachePtr cache_;
};

}  // namespace sgdrive
