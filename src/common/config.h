// Strict JSON configs: every key is read into a plain struct field by name; keys the reader never
// asked for, wrong types and out-of-range values are errors that name the file and the field.
//
//   ConfigReader r = ConfigReader::from_file("configs/world/tiny.json");
//   r.get("seed", cfg.seed);                       // optional: keeps the default when absent
//   r.get("lanes_max", cfg.lanes_max, 1, 3);       // optional, range-checked (inclusive)
//   r.section("town", cfg.town);                  // nested struct, via read_config(ConfigReader&, T&)
//   r.finish();                                    // throws on unknown keys
#pragma once

#include <nlohmann/json.hpp>

#include <set>
#include <string>

#include "common/error.h"

namespace sgdrive {

// Parses JSON text; a syntax error names `where` (the file or field it came from).
nlohmann::json parse_json(const std::string& text, const std::string& where);
// Reads and parses a JSON file; a missing file or a syntax error names the file.
nlohmann::json read_json_file(const std::string& path);

class ConfigReader {
 public:
  ConfigReader(nlohmann::json object, std::string where);
  static ConfigReader from_file(const std::string& path);

  bool has(const std::string& key) const { return object_.contains(key); }
  const std::string& where() const { return where_; }

  template <typename T>
  void get(const std::string& key, T& value) {
    if (!has(key)) return;
    used_.insert(key);
    try {
      value = object_.at(key).get<T>();
    } catch (const nlohmann::json::exception&) {
      fail("{}: field '{}' has the wrong type ({})", where_, key, object_.at(key).type_name());
    }
  }

  template <typename T>
  void get(const std::string& key, T& value, T lo, T hi) {
    get(key, value);
    if (!(value >= lo && value <= hi))
      fail("{}: field '{}' = {} is out of range [{}, {}]", where_, key, value, lo, hi);
  }

  template <typename T>
  void require(const std::string& key, T& value) {
    if (!has(key)) fail("{}: missing field '{}'", where_, key);
    get(key, value);
  }

  // A nested object; absent keys give an empty object, so its fields keep their defaults.
  ConfigReader child(const std::string& key);

  // A nested object read into a config struct by that struct's read_config(ConfigReader&, T&)
  // overload (found by argument-dependent lookup), which also rejects its unknown keys.
  template <typename T>
  void section(const std::string& key, T& config) {
    ConfigReader sub = child(key);
    read_config(sub, config);
  }

  // Throws naming the first key that no get/child call asked for.
  void finish() const;

 private:
  nlohmann::json object_;
  std::string where_;
  std::set<std::string> used_;
};

}  // namespace sgdrive
