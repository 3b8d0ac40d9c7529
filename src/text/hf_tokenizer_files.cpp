#include "text/hf_tokenizer_files.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <map>

#include "common/atomic_file.h"
#include "common/config.h"
#include "common/error.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::optional<json> read_optional_json(const fs::path& path) {
  if (!fs::exists(path)) return std::nullopt;
  return read_json_file(path.string());
}

// A special-token entry: "<|im_end|>", {"content": "<|im_end|>", ...} or null.
std::optional<std::string> token_name(const json& value, const std::string& where) {
  if (value.is_null()) return std::nullopt;
  if (value.is_string()) return value.get<std::string>();
  require(value.is_object() && value.contains("content") && value["content"].is_string(),
          "{}: expected a token string or {{\"content\": ...}}", where);
  return value["content"].get<std::string>();
}

void read_names(const json& file, const std::string& path, SpecialTokenNames& names) {
  require(file.is_object(), "{}: expected a JSON object", path);
  const std::pair<const char*, std::optional<std::string>*> singles[] = {
      {"eos_token", &names.eos}, {"pad_token", &names.pad}, {"bos_token", &names.bos}};
  for (const auto& [key, slot] : singles)
    if (file.contains(key) && !*slot) *slot = token_name(file[key], path + ": " + key);
  if (file.contains("additional_special_tokens") && names.additional.empty()) {
    const json& list = file["additional_special_tokens"];
    require(list.is_array(), "{}: additional_special_tokens must be a list", path);
    for (size_t i = 0; i < list.size(); ++i)
      if (auto name = token_name(list[i], fmt::format("{}: additional_special_tokens[{}]", path, i)))
        names.additional.push_back(*name);
  }
}

// The added tokens a file lists, by id. Matching options other than §8.2's (no lstrip, rstrip,
// single_word or normalisation) would tokenize differently, so they are refused.
std::map<int32_t, AddedToken> added_tokens_decoder(const json& decoder, const std::string& where) {
  require(decoder.is_object(), "{}: expected an object of id → token", where);
  std::map<int32_t, AddedToken> out;
  for (const auto& [key, entry] : decoder.items()) {
    const std::string at = where + "[\"" + key + "\"]";
    int32_t id = -1;
    try {
      size_t used = 0;
      id = std::stoi(key, &used);
      require(used == key.size() && id >= 0, "");
    } catch (...) {
      fail("{}: the key is not a token id", at);
    }
    require(entry.is_object() && entry.contains("content") && entry["content"].is_string(), "{}: no content", at);
    for (const char* flag : {"lstrip", "rstrip", "single_word", "normalized"})
      require(!entry.value(flag, false), "{}: {} = true is not supported (Qwen2's added tokens match verbatim)", at,
              flag);
    out[id] = {entry["content"].get<std::string>(), entry.value("special", true)};
  }
  return out;
}

std::map<int32_t, AddedToken> added_tokens_file(const json& file, const std::string& where) {
  require(file.is_object(), "{}: expected an object of token → id", where);
  std::map<int32_t, AddedToken> out;
  for (const auto& [content, id] : file.items()) {
    const int32_t value = json_to<int32_t>(id, where, content);
    require(value >= 0, "{}: '{}' has no valid id", where, content);
    out[value] = {content, true};
  }
  return out;
}

// Adds the tokens that tokenizer.json lacks, checking that the ones it has carry the same ids.
void merge_added_tokens(Tokenizer& tokenizer, const std::map<int32_t, AddedToken>& listed, const std::string& where) {
  std::vector<AddedToken> added = tokenizer.added_tokens();
  for (const auto& [id, token] : listed) {
    if (const std::optional<int32_t> known = tokenizer.token_to_id(token.content)) {
      require(*known == id, "{}: token '{}' has id {}, but {} in tokenizer.json", where, token.content, id, *known);
      continue;
    }
    const int32_t next = tokenizer.base_vocab_size() + int32_t(added.size());
    require(id == next, "{}: token '{}' has id {}, but the next free id is {}", where, token.content, id, next);
    added.push_back(token);
    tokenizer.set_added_tokens(added);
  }
}

}  // namespace

ModelTokenizer load_model_tokenizer(const std::string& dir) {
  const fs::path root(dir);
  const fs::path tokenizer_json = root / "tokenizer.json";
  require(fs::is_regular_file(tokenizer_json), "{}: no tokenizer.json (a Hugging Face model directory holds one)", dir);
  ModelTokenizer out{Tokenizer::from_tokenizer_json(tokenizer_json.string()), {}, {}};

  const fs::path config_path = root / "tokenizer_config.json";
  if (const std::optional<json> config = read_optional_json(config_path)) {
    require(config->is_object(), "{}: expected a JSON object", config_path.string());
    if (config->contains("added_tokens_decoder"))
      merge_added_tokens(out.tokenizer,
                         added_tokens_decoder((*config)["added_tokens_decoder"], config_path.string() + ": added_tokens_decoder"),
                         config_path.string());
    read_names(*config, config_path.string(), out.special);
  }
  const fs::path added_path = root / "added_tokens.json";
  if (const std::optional<json> added = read_optional_json(added_path))
    merge_added_tokens(out.tokenizer, added_tokens_file(*added, added_path.string()), added_path.string());
  const fs::path map_path = root / "special_tokens_map.json";
  if (const std::optional<json> map = read_optional_json(map_path)) read_names(*map, map_path.string(), out.special);

  std::vector<std::string> names = out.special.additional;  // every named special token must exist
  for (const auto* name : {&out.special.eos, &out.special.pad, &out.special.bos})
    if (*name) names.push_back(**name);
  for (const std::string& name : names) required_token_id(out.tokenizer, name, dir + " (special tokens)");

  const fs::path generation_path = root / "generation_config.json";
  if (const std::optional<json> generation = read_optional_json(generation_path)) {
    const std::string where = generation_path.string() + ": eos_token_id";
    require(generation->is_object(), "{}: expected a JSON object", generation_path.string());
    const json eos = generation->value("eos_token_id", json());
    for (const json& id : eos.is_array() ? eos : (eos.is_null() ? json::array() : json::array({eos}))) {
      require(id.is_number_integer() && id.get<int64_t>() >= 0 && id.get<int64_t>() < out.tokenizer.vocab_size(),
              "{}: {} is not a token id of the tokenizer ({} ids)", where, id.dump(), out.tokenizer.vocab_size());
      out.generation_eos_ids.push_back(id.get<int32_t>());
    }
  }
  return out;
}

void write_model_tokenizer(const std::string& dir, const Tokenizer& tokenizer, int model_max_length) {
  const fs::path root(dir);
  auto write = [&](const char* name, const json& value) {
    write_file_atomic((root / name).string(), value.dump(2) + "\n");
  };
  write_file_atomic((root / "tokenizer.json").string(), tokenizer.to_json().dump(2) + "\n");  // vocab in id order
  json decoder = json::object();
  for (size_t i = 0; i < tokenizer.added_tokens().size(); ++i) {
    const AddedToken& t = tokenizer.added_tokens()[i];
    decoder[std::to_string(tokenizer.base_vocab_size() + int32_t(i))] = {
        {"content", t.content}, {"lstrip", false}, {"normalized", false}, {"rstrip", false},
        {"single_word", false}, {"special", t.special}};
  }
  const json names = {{"eos_token", "<|im_end|>"}, {"pad_token", "<|endoftext|>"}};
  json config = {{"added_tokens_decoder", decoder},
                 {"bos_token", nullptr},
                 {"tokenizer_class", "Qwen2Tokenizer"},
                 {"model_max_length", model_max_length},
                 {"clean_up_tokenization_spaces", false},
                 {"errors", "replace"}};
  config.update(names);
  write("tokenizer_config.json", config);
  write("special_tokens_map.json", names);
  write("generation_config.json", {{"eos_token_id", required_token_id(tokenizer, "<|im_end|>", dir + ": the tokenizer")}});
}

int32_t required_token_id(const Tokenizer& tokenizer, const std::string& token, const std::string& where) {
  const std::optional<int32_t> id = tokenizer.token_to_id(token);
  require(id.has_value(), "{}: the tokenizer has no token '{}'", where, token);
  return *id;
}

}  // namespace sgdrive
