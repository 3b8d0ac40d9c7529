#include "common/config.h"

#include <fstream>
#include <sstream>

namespace sgdrive {

nlohmann::json parse_json(const std::string& text, const std::string& where) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    fail("{}: invalid JSON at byte {}", where, e.byte);
  }
}

nlohmann::json read_json_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail("{}: cannot open file", path);
  std::stringstream text;
  text << in.rdbuf();
  return parse_json(text.str(), path);
}

ConfigReader::ConfigReader(nlohmann::json object, std::string where)
    : object_(std::move(object)), where_(std::move(where)) {
  if (object_.is_null()) object_ = nlohmann::json::object();
  if (!object_.is_object()) fail("{}: expected a JSON object, got {}", where_, object_.type_name());
}

ConfigReader ConfigReader::from_file(const std::string& path) {
  return ConfigReader(read_json_file(path), path);
}

ConfigReader ConfigReader::child(const std::string& key) {
  used_.insert(key);
  nlohmann::json sub = has(key) ? object_.at(key) : nlohmann::json::object();
  if (!sub.is_object()) fail("{}: field '{}' must be an object", where_, key);
  return ConfigReader(std::move(sub), where_ + ": " + key);
}

void ConfigReader::finish() const {
  for (const auto& item : object_.items())
    if (!used_.count(item.key())) fail("{}: unknown field '{}'", where_, item.key());
}

}  // namespace sgdrive
