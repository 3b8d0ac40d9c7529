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

#include <limits>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include "common/error.h"

namespace sgdrive {

// Deeper nesting than any file we read needs; the limit keeps a hostile file from exhausting the
// stack in the recursive copies and destructors of nlohmann::json.
inline constexpr int kMaxJsonDepth = 128;

// Parses JSON text strictly: a syntax error, a number beyond double's range, nesting deeper than
// kMaxJsonDepth or a key repeated within one object is an Error naming `where` (the file or field
// the text came from). nlohmann would silently keep the last of repeated keys.
nlohmann::json parse_json(const std::string& text, const std::string& where);
// The same, null where `text` is not such JSON: for the lines of a log that a kill may have cut.
nlohmann::json parse_json_or_null(const std::string& text);
// Reads and parses a JSON file (a plain file only); a missing file or bad JSON names the file.
nlohmann::json read_json_file(const std::string& path);

// The dotted paths ("train.lr") at which two JSON values differ: a key in one object only, or
// values that are not both objects and are unequal.
std::vector<std::string> json_differences(const nlohmann::json& a, const nlohmann::json& b, const std::string& path = "");

// A JSON value as it was written, cut to a length fit for an error message.
std::string json_excerpt(const nlohmann::json& value);

// Converts `value` to T without the silent conversions of nlohmann's get<T>: an integer field
// takes only a whole JSON number within T's range (no truncated 2.7, no wrapped 4294967297 or
// -1), a floating field only a number within T's range, a bool only true/false, a vector only an
// array of such elements. A mismatch is an Error naming `where` and `key` and the value as written.
template <typename T>
T json_to(const nlohmann::json& value, const std::string& where, const std::string& key) {
  using Limits = std::numeric_limits<T>;
  if constexpr (std::is_same_v<T, bool>) {
    if (!value.is_boolean()) fail("{}: field '{}' must be true or false, got {}", where, key, json_excerpt(value));
    return value.get<bool>();
  } else if constexpr (std::is_integral_v<T>) {
    if (!value.is_number_integer())
      fail("{}: field '{}' must be an integer, got {}", where, key, json_excerpt(value));
    bool fits;
    if (value.is_number_unsigned()) {
      fits = value.get<uint64_t>() <= uint64_t(Limits::max());
    } else {
      const int64_t i = value.get<int64_t>();
      fits = i >= 0 ? uint64_t(i) <= uint64_t(Limits::max()) : Limits::is_signed && i >= int64_t(Limits::min());
    }
    if (!fits)
      fail("{}: field '{}' = {} is out of range [{}, {}]", where, key, json_excerpt(value), Limits::lowest(),
           Limits::max());
    return value.get<T>();
  } else if constexpr (std::is_floating_point_v<T>) {
    if (!value.is_number()) fail("{}: field '{}' must be a number, got {}", where, key, json_excerpt(value));
    const double d = value.get<double>();
    if (!(d >= -double(Limits::max()) && d <= double(Limits::max())))
      fail("{}: field '{}' = {} is out of range", where, key, json_excerpt(value));
    return T(d);
  } else if constexpr (std::is_same_v<T, std::vector<typename T::value_type>> &&
                       !std::is_same_v<typename T::value_type, std::string>) {
    if (!value.is_array()) fail("{}: field '{}' must be an array, got {}", where, key, json_excerpt(value));
    T out;
    for (size_t i = 0; i < value.size(); ++i)
      out.push_back(json_to<typename T::value_type>(value[i], where, fmt::format("{}[{}]", key, i)));
    return out;
  } else {
    try {
      return value.get<T>();
    } catch (const nlohmann::json::exception&) {
      fail("{}: field '{}' has the wrong type ({})", where, key, value.type_name());
    }
  }
}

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
    value = json_to<T>(object_.at(key), where_, key);
  }

  // The range is checked on the number as written, before it is converted to T.
  template <typename T>
  void get(const std::string& key, T& value, T lo, T hi) {
    static_assert(std::is_arithmetic_v<T>, "a range is for numbers");
    const bool written = has(key) && object_.at(key).is_number();
    if (written) {
      const auto number = object_.at(key).template get<long double>();
      if (!(number >= static_cast<long double>(lo) && number <= static_cast<long double>(hi)))
        fail("{}: field '{}' = {} is out of range [{}, {}]", where_, key, json_excerpt(object_.at(key)), lo, hi);
    }
    get(key, value);
    if (!(value >= lo && value <= hi)) fail("{}: field '{}' = {} is out of range [{}, {}]", where_, key, value, lo, hi);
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
