#include "common/config.h"

#include <vector>

#include "common/atomic_file.h"

namespace sgdrive {
namespace {

// Text cut to a length fit for an error message.
std::string excerpt(const std::string& text) { return text.size() > 60 ? text.substr(0, 60) + "..." : text; }

// nlohmann's own DOM builder, with a depth limit and a check for repeated keys on the way. The
// SAX interface is static (a template parameter of sax_parse), so these members hide the base's.
class StrictDomParser : public nlohmann::detail::json_sax_dom_parser<nlohmann::json> {
  using Base = nlohmann::detail::json_sax_dom_parser<nlohmann::json>;

 public:
  StrictDomParser(nlohmann::json& root, const std::string& where) : Base(root), where_(where) {}

  bool start_object(std::size_t size) {
    enter();
    keys_.emplace_back();
    return Base::start_object(size);
  }
  bool key(std::string& name) {
    if (!keys_.back().insert(name).second) fail("{}: key '{}' appears twice in one object", where_, excerpt(name));
    return Base::key(name);
  }
  bool end_object() {
    keys_.pop_back();
    --depth_;
    return Base::end_object();
  }
  bool start_array(std::size_t size) {
    enter();
    return Base::start_array(size);
  }
  bool end_array() {
    --depth_;
    return Base::end_array();
  }
  template <class Exception>
  bool parse_error(std::size_t byte, const std::string&, const Exception&) {
    // nlohmann reports a number beyond double's range (1e400) as out_of_range.
    if constexpr (std::is_same_v<Exception, nlohmann::json::out_of_range>) fail("{}: number out of range at byte {}", where_, byte);
    fail("{}: invalid JSON at byte {}", where_, byte);
  }

 private:
  void enter() {
    if (++depth_ > kMaxJsonDepth) fail("{}: JSON nested deeper than {} levels", where_, kMaxJsonDepth);
  }

  std::string where_;
  int depth_ = 0;
  std::vector<std::set<std::string>> keys_;
};

}  // namespace

nlohmann::json parse_json(const std::string& text, const std::string& where) {
  nlohmann::json root;
  StrictDomParser parser(root, where);
  nlohmann::json::sax_parse(text, &parser);
  return root;
}

nlohmann::json parse_json_or_null(const std::string& text) {
  try {
    return parse_json(text, "");
  } catch (const Error&) {
    return nullptr;
  }
}

nlohmann::json read_json_file(const std::string& path) { return parse_json(read_file(path), path); }

std::vector<std::string> json_differences(const nlohmann::json& a, const nlohmann::json& b, const std::string& path) {
  if (!a.is_object() || !b.is_object()) return a == b ? std::vector<std::string>{} : std::vector<std::string>{path};
  std::vector<std::string> out;
  std::set<std::string> keys;
  for (const auto& item : a.items()) keys.insert(item.key());
  for (const auto& item : b.items()) keys.insert(item.key());
  for (const std::string& key : keys) {
    const std::string at = path.empty() ? key : path + "." + key;
    if (!a.contains(key) || !b.contains(key)) out.push_back(at);
    else for (std::string& d : json_differences(a[key], b[key], at)) out.push_back(std::move(d));
  }
  return out;
}

std::string json_excerpt(const nlohmann::json& value) {
  return excerpt(value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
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
