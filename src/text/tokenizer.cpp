#include "text/tokenizer.h"

#include <algorithm>
#include <filesystem>
#include <mutex>
#include <queue>
#include <shared_mutex>

#include "common/atomic_file.h"
#include "common/config.h"
#include "common/error.h"
#include "common/presets.h"
#include "text/byte_level.h"
#include "text/hf_tokenizer_files.h"
#include "text/unicode.h"

namespace sgdrive {

const std::vector<AddedToken>& internvl3_added_tokens() {
  // §8.2, ids 151643-151673: Qwen2.5's 22 (the tool / FIM / repo ones are not special), then
  // InternVL's 9 image and grounding tokens.
  static const std::vector<AddedToken> tokens = {
      {"<|endoftext|>", true},    {"<|im_start|>", true},     {"<|im_end|>", true},
      {"<|object_ref_start|>", true}, {"<|object_ref_end|>", true}, {"<|box_start|>", true},
      {"<|box_end|>", true},      {"<|quad_start|>", true},   {"<|quad_end|>", true},
      {"<|vision_start|>", true}, {"<|vision_end|>", true},   {"<|vision_pad|>", true},
      {"<|image_pad|>", true},    {"<|video_pad|>", true},    {"<tool_call>", false},
      {"</tool_call>", false},    {"<|fim_prefix|>", false},  {"<|fim_middle|>", false},
      {"<|fim_suffix|>", false},  {"<|fim_pad|>", false},     {"<|repo_name|>", false},
      {"<|file_sep|>", false},    {"<img>", true},            {"</img>", true},
      {"<IMG_CONTEXT>", true},    {"<quad>", true},           {"</quad>", true},
      {"<ref>", true},            {"</ref>", true},           {"<box>", true},
      {"</box>", true}};
  return tokens;
}

const std::vector<std::string>& sgdrive_added_tokens() {
  static const std::vector<std::string> tokens = {"<WORLD TOKEN>", "<world>", "</world>",
                                                  "<DREAM TOKEN>", "<dream>", "</dream>"};
  return tokens;
}

// ---------------------------------------------------------------------------------------------
// Cache

struct Tokenizer::Cache {
  static constexpr size_t kMaxEntries = 1 << 16;  // a few MB; cleared when full
  std::shared_mutex mutex;
  std::unordered_map<std::string, std::vector<int32_t>> entries;
};

Tokenizer::CachePtr::CachePtr() : cache(std::make_unique<Cache>()) {}
Tokenizer::CachePtr::CachePtr(const CachePtr&) : cache(std::make_unique<Cache>()) {}
Tokenizer::CachePtr::CachePtr(CachePtr&& o) noexcept : cache(std::move(o.cache)) {}
Tokenizer::CachePtr& Tokenizer::CachePtr::operator=(const CachePtr&) {
  cache = std::make_unique<Cache>();
  return *this;
}
Tokenizer::CachePtr& Tokenizer::CachePtr::operator=(CachePtr&& o) noexcept {
  cache = std::move(o.cache);
  return *this;
}
Tokenizer::CachePtr::~CachePtr() = default;

// ---------------------------------------------------------------------------------------------
// Loading

namespace {

using json = nlohmann::json;

uint64_t pair_key(int32_t left, int32_t right) { return uint64_t(uint32_t(left)) << 32 | uint32_t(right); }

const json& field(const json& object, const char* key, const std::string& where) {
  if (!object.is_object() || !object.contains(key)) fail("{}: missing field '{}'", where, key);
  return object.at(key);
}

std::string string_field(const json& object, const char* key, const std::string& where) {
  const json& value = field(object, key, where);
  if (!value.is_string()) fail("{}: field '{}' must be a string, not {}", where, key, value.type_name());
  return value.get<std::string>();
}

bool bool_field(const json& object, const char* key, bool fallback, const std::string& where) {
  if (!object.contains(key) || object.at(key).is_null()) return fallback;
  const json& value = object.at(key);
  if (!value.is_boolean()) fail("{}: field '{}' must be true or false, not {}", where, key, value.type_name());
  return value.get<bool>();
}

// Keys of a Hugging Face tokenizer.json (and of its "model"); any other is a typo or a format
// this reader does not know, and is refused rather than ignored.
void require_known_keys(const json& object, std::initializer_list<const char*> known, const std::string& where) {
  for (const auto& item : object.items())
    if (std::none_of(known.begin(), known.end(), [&](const char* k) { return item.key() == k; }))
      fail("{}: unknown field '{}'", where, item.key());
}

// Rejects pipelines this implementation would silently tokenize differently (§8.1).
void check_pipeline(const json& file, const std::string& where) {
  require_known_keys(file, {"version", "truncation", "padding", "added_tokens", "normalizer", "pre_tokenizer",
                            "post_processor", "decoder", "model"}, where);
  const json& model = field(file, "model", where);
  if (!model.is_object()) fail("{}: field 'model' must be an object", where);
  require_known_keys(model, {"type", "dropout", "unk_token", "continuing_subword_prefix", "end_of_word_suffix",
                             "fuse_unk", "byte_fallback", "ignore_merges", "vocab", "merges"}, where + ": model");
  if (model.contains("type") && model.at("type") != "BPE")
    fail("{}: model.type is {}, only BPE is supported", where, model.at("type").dump());
  if (bool_field(model, "byte_fallback", false, where)) fail("{}: model.byte_fallback true is not supported", where);
  if (bool_field(model, "ignore_merges", false, where)) fail("{}: model.ignore_merges true is not supported", where);
  for (const char* key : {"continuing_subword_prefix", "end_of_word_suffix"})
    if (model.contains(key) && !model.at(key).is_null() && model.at(key) != "")
      fail("{}: model.{} must be empty (byte-level BPE)", where, key);
  if (file.contains("normalizer") && (!file.at("normalizer").is_object() || file.at("normalizer").value("type", "") != "NFC"))
    fail("{}: normalizer must be {{\"type\": \"NFC\"}} (Qwen2), got {}", where, file.at("normalizer").dump());
  if (file.contains("pre_tokenizer")) {
    const json& pre = file.at("pre_tokenizer");
    const json* steps = pre.is_object() && pre.value("type", "") == "Sequence" ? &pre.at("pretokenizers") : nullptr;
    bool ok = steps && steps->is_array() && steps->size() == 2 && steps->at(0).value("type", "") == "Split" &&
              steps->at(0).contains("pattern") && steps->at(0).at("pattern").value("Regex", "") == PreTokenizer::hf_pattern() &&
              steps->at(0).value("behavior", "") == "Isolated" && !steps->at(0).value("invert", false) &&
              steps->at(1).value("type", "") == "ByteLevel" && !steps->at(1).value("add_prefix_space", true);
    if (!ok) fail("{}: pre_tokenizer must be Qwen2's: Sequence[Split(the §8.4 regex, Isolated), ByteLevel(add_prefix_space false)]", where);
  }
  if (file.contains("decoder") && (!file.at("decoder").is_object() || file.at("decoder").value("type", "") != "ByteLevel"))
    fail("{}: decoder must be ByteLevel, got {}", where, file.at("decoder").dump());
}

std::unordered_map<std::string, int32_t> read_vocab(const json& vocab, const std::string& where) {
  if (!vocab.is_object()) fail("{}: the vocabulary must be an object (token -> id), not {}", where, vocab.type_name());
  std::unordered_map<std::string, int32_t> out;
  out.reserve(vocab.size());
  for (const auto& [token, id] : vocab.items()) {
    out.emplace(token, json_to<int32_t>(id, where, token));
  }
  return out;
}

std::vector<AddedToken> read_added_tokens(const json& file, int32_t first_id, const std::string& where) {
  if (!file.contains("added_tokens")) return {};
  const json& list = file.at("added_tokens");
  if (!list.is_array()) fail("{}: added_tokens must be a list", where);
  std::vector<std::pair<int64_t, AddedToken>> by_id;
  for (size_t i = 0; i < list.size(); ++i) {
    std::string at = fmt::format("{}: added_tokens[{}]", where, i);
    const json& entry = list[i];
    const json& id = field(entry, "id", at);
    if (!id.is_number_integer()) fail("{}: field 'id' must be an integer", at);
    for (const char* key : {"lstrip", "rstrip", "single_word"})
      if (bool_field(entry, key, false, at)) fail("{}: {} true is not supported (§8.2 has none)", at, key);
    by_id.push_back({id.get<int64_t>(), {string_field(entry, "content", at), bool_field(entry, "special", false, at)}});
  }
  std::sort(by_id.begin(), by_id.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<AddedToken> out;
  for (size_t i = 0; i < by_id.size(); ++i) {
    if (by_id[i].first != first_id + int64_t(i))
      fail("{}: added token '{}' has id {}, expected {} (added ids must follow the vocabulary without gaps)", where,
           by_id[i].second.content, by_id[i].first, first_id + int64_t(i));
    out.push_back(by_id[i].second);
  }
  return out;
}

// The pieces of a merge written "A B".
std::pair<std::string, std::string> split_merge(const std::string& text, const std::string& where) {
  size_t space = text.find(' ');
  if (space == std::string::npos || space == 0 || space + 1 == text.size() || text.find(' ', space + 1) != std::string::npos)
    fail("{}: merge '{}' is not two tokens separated by one space", where, text);
  return {text.substr(0, space), text.substr(space + 1)};
}

// Builds a tokenizer from string-level files, checking the §8.1 invariants.
Tokenizer build_checked(const std::unordered_map<std::string, int32_t>& vocab,
                               const std::vector<std::pair<std::string, std::string>>& merges,
                               const std::vector<AddedToken>& added, const std::string& where) {
  size_t n = vocab.size();
  if (n != 256 + merges.size())
    fail("{}: {} vocabulary entries and {} merges; a byte-level BPE vocabulary has 256 + merges entries (§8.1)",
         where, n, merges.size());
  std::vector<const std::string*> by_id(n, nullptr);
  for (const auto& [token, id] : vocab) {
    if (id < 0 || size_t(id) >= n) fail("{}: token '{}' has id {}, outside [0, {})", where, token, id, n);
    if (by_id[id]) fail("{}: id {} is used by both '{}' and '{}'", where, id, *by_id[id], token);
    by_id[id] = &token;
  }
  const ByteLevelAlphabet& alphabet = byte_level_alphabet();
  for (int id = 0; id < 256; ++id)
    if (*by_id[id] != alphabet.utf8_of_id[id])
      fail("{}: id {} is '{}', expected the byte symbol '{}' (ids 0-255 are the bytes in bytes_to_unicode order, §8.5)",
           where, id, *by_id[id], alphabet.utf8_of_id[id]);
  std::vector<std::pair<int32_t, int32_t>> id_merges;
  id_merges.reserve(merges.size());
  for (size_t m = 0; m < merges.size(); ++m) {
    const auto& [a, b] = merges[m];
    auto left = vocab.find(a), right = vocab.find(b);
    if (left == vocab.end() || right == vocab.end())
      fail("{}: merge {} ('{}' '{}') uses a token that is not in the vocabulary", where, m, a, b);
    if (*by_id[256 + m] != a + b)
      fail("{}: merge {} ('{}' '{}') must produce id {} (rank = id - 256, §8.1), but id {} is '{}'", where, m, a, b,
           256 + m, 256 + m, *by_id[256 + m]);
    id_merges.push_back({left->second, right->second});
  }
  return Tokenizer::from_merges(id_merges, added, where);
}

}  // namespace

Tokenizer Tokenizer::from_merges(const std::vector<std::pair<int32_t, int32_t>>& merges,
                                 const std::vector<AddedToken>& added_tokens, const std::string& where) {
  Tokenizer t;
  const ByteLevelAlphabet& alphabet = byte_level_alphabet();
  t.token_strings_.reserve(256 + merges.size());
  for (int id = 0; id < 256; ++id) {
    t.token_strings_.push_back(alphabet.utf8_of_id[id]);
    t.token_bytes_.push_back(std::string(1, char(alphabet.byte_of_id[id])));
  }
  t.vocab_.reserve(256 + merges.size());
  t.merge_rank_.reserve(merges.size());
  for (int id = 0; id < 256; ++id) t.vocab_.emplace(t.token_strings_[id], id);
  for (const auto& [left, right] : merges) t.add_merge(left, right, where);
  t.set_added_tokens(added_tokens);
  return t;
}

void Tokenizer::add_merge(int32_t left, int32_t right, const std::string& where) {
  int32_t id = base_vocab_size();
  int32_t rank = int32_t(merges_.size());
  // Parts made by later merges would be legal BPE, but their strings are not known yet here.
  if (left < 0 || right < 0 || left >= id || right >= id)
    fail("{}: merge {} ({}, {}) refers to an id not defined before it", where, rank, left, right);
  if (!merge_rank_.emplace(pair_key(left, right), rank).second)
    fail("{}: merge {} ('{}' '{}') is listed twice", where, rank, token_strings_[left], token_strings_[right]);
  std::string token = token_strings_[left] + token_strings_[right];
  if (!vocab_.emplace(token, id).second)
    fail("{}: merge {} produces '{}', which is already token {}", where, rank, token, vocab_.at(token));
  token_strings_.push_back(std::move(token));
  token_bytes_.push_back(token_bytes_[left] + token_bytes_[right]);
  merges_.push_back({left, right});
}

Tokenizer Tokenizer::from_json(const json& file, const std::string& where) {
  check_pipeline(file, where);
  const json& model = field(file, "model", where);
  std::unordered_map<std::string, int32_t> vocab = read_vocab(field(model, "vocab", where + ": model"), where + ": model.vocab");
  const json& merge_list = field(model, "merges", where + ": model");
  if (!merge_list.is_array()) fail("{}: model.merges must be a list", where);
  std::vector<std::pair<std::string, std::string>> merges;
  merges.reserve(merge_list.size());
  for (size_t m = 0; m < merge_list.size(); ++m) {
    const json& entry = merge_list[m];
    std::string at = fmt::format("{}: model.merges[{}]", where, m);
    if (entry.is_string()) merges.push_back(split_merge(entry.get<std::string>(), at));
    else if (entry.is_array() && entry.size() == 2 && entry[0].is_string() && entry[1].is_string())
      merges.push_back({entry[0].get<std::string>(), entry[1].get<std::string>()});
    else fail("{}: a merge is \"A B\" or [\"A\", \"B\"], not {}", at, entry.dump());
  }
  std::vector<AddedToken> added = read_added_tokens(file, int32_t(256 + merges.size()), where);
  return build_checked(vocab, merges, added, where);
}

Tokenizer Tokenizer::from_tokenizer_json(const std::string& path) { return from_json(read_json_file(path), path); }

Tokenizer Tokenizer::from_vocab_merges(const std::string& vocab_path, const std::string& merges_path,
                                       const std::vector<AddedToken>& added_tokens) {
  std::unordered_map<std::string, int32_t> vocab = read_vocab(read_json_file(vocab_path), vocab_path);
  std::string text = read_file(merges_path);
  std::vector<std::pair<std::string, std::string>> merges;
  size_t line_number = 0;
  for (size_t start = 0; start < text.size();) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(start, end - start);
    start = end + 1;
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || (line_number == 1 && line.rfind("#version", 0) == 0)) continue;
    merges.push_back(split_merge(line, fmt::format("{}: line {}", merges_path, line_number)));
  }
  return build_checked(vocab, merges, added_tokens, vocab_path + " + " + merges_path);
}

std::vector<std::string> Tokenizer::preset_names() { return builtin_preset_names("tokenizer"); }

Tokenizer Tokenizer::preset(const std::string& name) {
  for (const auto& p : builtin_presets("tokenizer")) {
    if (p.name != name) continue;
    std::string where = fmt::format("tokenizer preset '{}'", name);
    try {
      return from_json(json::parse(p.json), where);
    } catch (const json::exception& e) {
      fail("{}: {}", where, e.what());
    }
  }
  fail("unknown tokenizer preset '{}' (presets: {})", name, fmt::join(preset_names(), ", "));
}

Tokenizer Tokenizer::load(const std::string& name_or_path) {
  std::vector<std::string> names = preset_names();
  if (std::find(names.begin(), names.end(), name_or_path) != names.end()) return preset(name_or_path);
  if (!std::filesystem::exists(name_or_path))
    fail("tokenizer '{}' is neither a preset ({}) nor an existing file", name_or_path, fmt::join(names, ", "));
  if (std::filesystem::is_directory(name_or_path))  // a Hugging Face model directory
    return load_model_tokenizer(name_or_path).tokenizer;
  return from_tokenizer_json(name_or_path);
}

// ---------------------------------------------------------------------------------------------
// Added tokens

void Tokenizer::set_added_tokens(const std::vector<AddedToken>& tokens) {
  std::vector<AddedToken> added;
  std::unordered_map<std::string, int32_t> ids;
  for (const AddedToken& token : tokens) {
    require(!token.content.empty(), "added token {}: empty content", added.size());
    require(find_invalid_utf8(token.content) == std::string::npos, "added token '{}': invalid UTF-8", token.content);
    require(ids.emplace(token.content, base_vocab_size() + int32_t(added.size())).second,
            "added token '{}' is listed twice", token.content);
    added.push_back(token);
  }
  added_ = std::move(added);
  added_ids_ = std::move(ids);
  std::fill(std::begin(added_first_byte_), std::end(added_first_byte_), false);
  for (const AddedToken& token : added_) added_first_byte_[uint8_t(token.content[0])] = true;
}

int Tokenizer::add_special_tokens(const std::vector<std::string>& contents) {
  std::vector<AddedToken> tokens = added_;
  int added = 0;
  for (const std::string& content : contents) {
    bool exists = token_to_id(content).has_value() ||
                  std::any_of(tokens.begin(), tokens.end(), [&](const AddedToken& t) { return t.content == content; });
    if (exists) continue;
    tokens.push_back({content, true});
    ++added;
  }
  set_added_tokens(tokens);
  return added;
}

std::optional<int32_t> Tokenizer::token_to_id(const std::string& token) const {
  if (auto it = added_ids_.find(token); it != added_ids_.end()) return it->second;
  if (auto it = vocab_.find(token); it != vocab_.end()) return it->second;
  return std::nullopt;
}

std::string Tokenizer::id_to_token(int32_t id) const {
  require(id >= 0 && id < vocab_size(), "token id {} is out of range [0, {})", id, vocab_size());
  return id < base_vocab_size() ? token_strings_[id] : added_[id - base_vocab_size()].content;
}

// ---------------------------------------------------------------------------------------------
// Encoding

std::vector<int32_t> Tokenizer::bpe(std::string_view bytes) const {
  struct Symbol {
    int32_t id, prev, next;
    bool alive;
  };
  struct Candidate {
    int32_t rank, pos;
    bool operator>(const Candidate& o) const { return rank != o.rank ? rank > o.rank : pos > o.pos; }
  };
  const ByteLevelAlphabet& alphabet = byte_level_alphabet();
  int32_t n = int32_t(bytes.size());
  std::vector<Symbol> symbols(n);
  for (int32_t i = 0; i < n; ++i) symbols[i] = {alphabet.id_of_byte[uint8_t(bytes[i])], i - 1, i + 1 < n ? i + 1 : -1, true};
  auto rank_of = [&](int32_t left, int32_t right) {
    auto it = merge_rank_.find(pair_key(left, right));
    return it == merge_rank_.end() ? -1 : it->second;
  };
  // HF's Word::merge_all: lowest rank first, leftmost first among equal ranks; entries made stale
  // by an earlier merge are skipped when popped.
  std::priority_queue<Candidate, std::vector<Candidate>, std::greater<Candidate>> queue;
  for (int32_t i = 0; i + 1 < n; ++i)
    if (int32_t r = rank_of(symbols[i].id, symbols[i + 1].id); r >= 0) queue.push({r, i});
  while (!queue.empty()) {
    Candidate top = queue.top();
    queue.pop();
    Symbol& s = symbols[top.pos];
    if (!s.alive || s.next < 0 || rank_of(s.id, symbols[s.next].id) != top.rank) continue;
    Symbol& right = symbols[s.next];
    s.id = 256 + top.rank;
    right.alive = false;
    s.next = right.next;
    if (s.next >= 0) symbols[s.next].prev = top.pos;
    if (s.prev >= 0)
      if (int32_t r = rank_of(symbols[s.prev].id, s.id); r >= 0) queue.push({r, s.prev});
    if (s.next >= 0)
      if (int32_t r = rank_of(s.id, symbols[s.next].id); r >= 0) queue.push({r, top.pos});
  }
  std::vector<int32_t> ids;
  for (int32_t i = 0; i >= 0 && i < n; i = symbols[i].next) ids.push_back(symbols[i].id);
  return ids;
}

void Tokenizer::encode_ordinary(std::string_view text, std::vector<int32_t>& ids) const {
  const ByteLevelAlphabet& alphabet = byte_level_alphabet();
  Cache& cache = *cache_.cache;
  for (std::string_view piece : pre_tokenizer_.split(text)) {
    if (piece.size() == 1) {  // a single byte is its own token
      ids.push_back(alphabet.id_of_byte[uint8_t(piece[0])]);
      continue;
    }
    std::string key(piece);
    {
      std::shared_lock lock(cache.mutex);
      if (auto it = cache.entries.find(key); it != cache.entries.end()) {
        ids.insert(ids.end(), it->second.begin(), it->second.end());
        continue;
      }
    }
    std::vector<int32_t> piece_ids = bpe(piece);
    ids.insert(ids.end(), piece_ids.begin(), piece_ids.end());
    std::unique_lock lock(cache.mutex);
    if (cache.entries.size() >= Cache::kMaxEntries) cache.entries.clear();
    cache.entries.emplace(std::move(key), std::move(piece_ids));
  }
}

std::optional<int32_t> Tokenizer::match_added(std::string_view text, size_t at, size_t& length) const {
  if (!added_first_byte_[uint8_t(text[at])]) return std::nullopt;
  std::optional<int32_t> best;
  length = 0;
  for (size_t i = 0; i < added_.size(); ++i) {
    const std::string& content = added_[i].content;
    if (content.size() > length && text.compare(at, content.size(), content) == 0) {
      best = base_vocab_size() + int32_t(i);
      length = content.size();
    }
  }
  return best;
}

std::vector<std::pair<std::string_view, int32_t>> Tokenizer::split_added(std::string_view text) const {
  std::vector<std::pair<std::string_view, int32_t>> pieces;
  size_t segment = 0;
  for (size_t i = 0; i < text.size();) {
    size_t length = 0;
    if (std::optional<int32_t> id = match_added(text, i, length)) {
      if (i > segment) pieces.push_back({text.substr(segment, i - segment), -1});
      pieces.push_back({text.substr(i, length), *id});
      i += length;
      segment = i;
    } else {
      ++i;
    }
  }
  if (segment < text.size()) pieces.push_back({text.substr(segment), -1});
  return pieces;
}

std::vector<int32_t> Tokenizer::encode(std::string_view text) const {
  size_t bad = find_invalid_utf8(text);
  if (bad != std::string::npos) fail("encode: the text is not valid UTF-8 (byte {} of {})", bad, text.size());
  std::string normalized = nfc(text);
  std::vector<int32_t> ids;
  ids.reserve(normalized.size() / 3 + 1);
  for (const auto& [piece, id] : split_added(normalized)) {
    if (id >= 0) ids.push_back(id);
    else encode_ordinary(piece, ids);
  }
  return ids;
}

// ---------------------------------------------------------------------------------------------
// Decoding and writing

std::string Tokenizer::decode(const std::vector<int32_t>& ids, bool skip_special_tokens) const {
  std::string bytes;
  for (int32_t id : ids) {
    require(id >= 0 && id < vocab_size(), "decode: token id {} is out of range [0, {})", id, vocab_size());
    if (id < base_vocab_size()) {
      bytes += token_bytes_[id];
    } else {
      const AddedToken& token = added_[id - base_vocab_size()];
      if (!(skip_special_tokens && token.special)) bytes += token.content;
    }
  }
  // Added contents are valid UTF-8, so decoding the joined bytes equals decoding each byte run on
  // its own (HF's slow decode); a skipped special token joins its neighbours' bytes, as in HF.
  return utf8_replace_invalid(bytes);
}

nlohmann::ordered_json Tokenizer::to_json() const {
  using ojson = nlohmann::ordered_json;
  ojson byte_level = {{"type", "ByteLevel"}, {"add_prefix_space", false}, {"trim_offsets", false}, {"use_regex", false}};
  ojson added = ojson::array();
  for (size_t i = 0; i < added_.size(); ++i)
    added.push_back({{"id", base_vocab_size() + int32_t(i)}, {"content", added_[i].content}, {"single_word", false},
                     {"lstrip", false}, {"rstrip", false}, {"normalized", false}, {"special", added_[i].special}});
  ojson vocab = ojson::object();
  for (size_t id = 0; id < token_strings_.size(); ++id) vocab[token_strings_[id]] = id;
  ojson merges = ojson::array();
  for (const auto& [left, right] : merges_) merges.push_back({token_strings_[left], token_strings_[right]});
  ojson split = {{"type", "Split"}, {"pattern", {{"Regex", PreTokenizer::hf_pattern()}}}, {"behavior", "Isolated"}, {"invert", false}};
  return {{"version", "1.0"},
          {"truncation", nullptr},
          {"padding", nullptr},
          {"added_tokens", added},
          {"normalizer", {{"type", "NFC"}}},
          {"pre_tokenizer", {{"type", "Sequence"}, {"pretokenizers", {split, byte_level}}}},
          {"post_processor", byte_level},
          {"decoder", byte_level},
          {"model", {{"type", "BPE"}, {"dropout", nullptr}, {"unk_token", nullptr}, {"continuing_subword_prefix", ""},
                     {"end_of_word_suffix", ""}, {"fuse_unk", false}, {"byte_fallback", false},
                     {"ignore_merges", false}, {"vocab", vocab}, {"merges", merges}}}};
}

}  // namespace sgdrive
