#include "navsim/scene_filter.h"

#include <cctype>
#include <map>

#include "common/atomic_file.h"
#include "common/error.h"

namespace sgdrive {
namespace {

// A scalar or a list of scalars, as the filter yamls use them; `null` and `~` are null.
struct YamlValue {
  int line = 0;
  bool is_list = false;
  bool is_null = false;
  std::string scalar;
  bool quoted = false;
  std::vector<std::string> items;
};

std::string trim(const std::string& s) {
  size_t b = s.find_first_not_of(" \t\r"), e = s.find_last_not_of(" \t\r");
  return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

class YamlReader {
 public:
  YamlReader(const std::string& text, std::string file) : file_(std::move(file)) {
    size_t start = 0;
    while (start <= text.size()) {
      size_t end = text.find('\n', start);
      if (end == std::string::npos) end = text.size();
      lines_.push_back(text.substr(start, end - start));
      start = end + 1;
    }
  }

  // Top-level keys in file order; a repeated key is an error.
  std::vector<std::pair<std::string, YamlValue>> read() {
    std::vector<std::pair<std::string, YamlValue>> out;
    std::map<std::string, int> seen;
    for (size_t i = 0; i < lines_.size(); ++i) {
      const std::string line = strip_comment(lines_[i]);
      if (trim(line).empty()) continue;
      require(!std::isspace(static_cast<unsigned char>(line[0])) && line[0] != '-', "{}:{}: expected 'key: value'",
              file_, i + 1);
      const size_t colon = line.find(':');
      require(colon != std::string::npos, "{}:{}: expected 'key: value'", file_, i + 1);
      const std::string key = trim(line.substr(0, colon));
      const auto [first, fresh] = seen.emplace(key, int(i + 1));
      require(fresh, "{}:{}: key '{}' repeats line {}", file_, i + 1, key, first->second);
      YamlValue value;
      value.line = int(i + 1);
      const std::string rest = trim(line.substr(colon + 1));
      if (!rest.empty() && rest[0] == '[') {
        value.is_list = true;
        require(rest.back() == ']', "{}:{}: {}: a flow list must close on its line", file_, i + 1, key);
        std::string inner = trim(rest.substr(1, rest.size() - 2));
        size_t p = 0;
        while (!inner.empty() && p <= inner.size()) {
          size_t comma = next_comma(inner, p);
          value.items.push_back(scalar(trim(inner.substr(p, comma - p)), i, key).first);
          p = comma + 1;
        }
      } else if (rest.empty()) {
        // A block list on the following indented "- item" lines, or null.
        size_t j = i + 1;
        for (; j < lines_.size(); ++j) {
          const std::string item = strip_comment(lines_[j]);
          const std::string t = trim(item);
          if (t.empty()) continue;
          if (t[0] != '-') break;  // the next key
          require(t.size() == 1 || t[1] == ' ', "{}:{}: {}: expected '- item'", file_, j + 1, key);
          value.items.push_back(scalar(trim(t.substr(1)), j, key).first);
          value.is_list = true;
          i = j;
        }
        value.is_null = !value.is_list;
      } else {
        auto [text, quoted] = scalar(rest, i, key);
        value.scalar = text;
        value.quoted = quoted;
        value.is_null = !quoted && (text == "null" || text == "~" || text == "Null" || text == "NULL");
      }
      out.emplace_back(key, std::move(value));
    }
    return out;
  }

  const std::string& file() const { return file_; }

 private:
  // The line without a trailing "# comment" (a # inside quotes or glued to a word is kept).
  static std::string strip_comment(const std::string& line) {
    char quote = 0;
    for (size_t k = 0; k < line.size(); ++k) {
      const char c = line[k];
      if (quote) {
        if (c == quote) quote = 0;
      } else if (c == '\'' || c == '"') {
        quote = c;
      } else if (c == '#' && (k == 0 || std::isspace(static_cast<unsigned char>(line[k - 1])))) {
        return line.substr(0, k);
      }
    }
    return line;
  }
  static size_t next_comma(const std::string& s, size_t from) {
    char quote = 0;
    for (size_t k = from; k < s.size(); ++k) {
      if (quote) {
        if (s[k] == quote) quote = 0;
      } else if (s[k] == '\'' || s[k] == '"') {
        quote = s[k];
      } else if (s[k] == ',') {
        return k;
      }
    }
    return s.size();
  }
  // A plain or quoted scalar; single quotes escape ' as '', double quotes take \" and \\.
  std::pair<std::string, bool> scalar(const std::string& s, size_t index, const std::string& key) const {
    if (s.empty() || (s[0] != '\'' && s[0] != '"')) return {s, false};
    const char q = s[0];
    std::string out;
    size_t k = 1;
    for (; k < s.size(); ++k) {
      if (s[k] == q) {
        if (q == '\'' && k + 1 < s.size() && s[k + 1] == '\'') {
          out += '\'';
          ++k;
          continue;
        }
        break;
      }
      if (q == '"' && s[k] == '\\' && k + 1 < s.size()) ++k;
      out += s[k];
    }
    require(k == s.size() - 1, "{}:{}: {}: unterminated or trailing text after quoted value", file_, index + 1, key);
    return {out, true};
  }

  std::string file_;
  std::vector<std::string> lines_;
};

int integer(const YamlValue& v, const std::string& file, const std::string& key, int min) {
  char* end = nullptr;
  const long n = std::strtol(v.scalar.c_str(), &end, 10);
  require(!v.is_list && !v.is_null && !v.scalar.empty() && *end == '\0' && n >= min && n < (1L << 30),
          "{}:{}: {} must be an integer >= {}, found '{}'", file, v.line, key, min, v.scalar);
  return int(n);
}

bool boolean(const YamlValue& v, const std::string& file, const std::string& key) {
  static const std::map<std::string, bool> words = {{"true", true}, {"True", true}, {"false", false}, {"False", false}};
  auto it = words.find(v.scalar);
  require(!v.is_list && !v.quoted && it != words.end(), "{}:{}: {} must be true or false, found '{}'", file, v.line, key,
          v.scalar);
  return it->second;
}

std::optional<std::vector<std::string>> list(const YamlValue& v, const std::string& file, const std::string& key) {
  if (v.is_null) return std::nullopt;
  require(v.is_list, "{}:{}: {} must be a list or null", file, v.line, key);
  return v.items;
}

}  // namespace

NavsimSceneFilter parse_scene_filter(const std::string& text, const std::string& file) {
  NavsimSceneFilter filter;
  for (const auto& [key, value] : YamlReader(text, file).read()) {
    if (key == "_target_" || key == "_convert_") continue;  // Hydra's instantiation keys
    if (key == "num_history_frames") filter.num_history_frames = integer(value, file, key, 1);
    else if (key == "num_future_frames") filter.num_future_frames = integer(value, file, key, 0);
    else if (key == "frame_interval") filter.frame_interval = value.is_null ? std::nullopt : std::optional(integer(value, file, key, 1));
    else if (key == "has_route") filter.has_route = boolean(value, file, key);
    else if (key == "max_scenes") filter.max_scenes = value.is_null ? std::nullopt : std::optional(integer(value, file, key, 1));
    else if (key == "log_names") filter.log_names = list(value, file, key);
    else if (key == "tokens") filter.tokens = list(value, file, key);
    else if (key == "include_synthetic_scenes")
      require(!boolean(value, file, key), "{}:{}: synthetic (two-stage) scenes are not supported by sgdrive", file,
              value.line);
    else if (key == "synthetic_scene_tokens" || key == "all_mapping" || key == "reactive_synthetic_initial_tokens" ||
             key == "non_reactive_synthetic_initial_tokens")
      continue;  // read by NAVSIM only with include_synthetic_scenes
    else fail("{}:{}: unknown scene filter key '{}'", file, value.line, key);
  }
  return filter;
}

NavsimSceneFilter read_scene_filter(const std::string& path) { return parse_scene_filter(read_file(path), path); }

NavsimSplit read_train_test_split(const std::string& path) {
  // `defaults:` holds "- scene_filter: NAME": read it line by line rather than as a list of maps.
  const std::string text = read_file(path);
  NavsimSplit split;
  size_t start = 0;
  int number = 0;
  while (start < text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    const std::string line = trim(text.substr(start, end - start));
    ++number;
    start = end + 1;
    auto value_after = [&](const std::string& prefix) {
      std::string v = trim(line.substr(prefix.size()));
      if (v.size() >= 2 && (v[0] == '\'' || v[0] == '"') && v.back() == v[0]) v = v.substr(1, v.size() - 2);
      return v;
    };
    if (line.rfind("- scene_filter:", 0) == 0) split.scene_filter = value_after("- scene_filter:");
    else if (line.rfind("data_split:", 0) == 0) split.data_split = value_after("data_split:");
  }
  require(!split.scene_filter.empty(), "{}: no '- scene_filter: NAME' under defaults", path);
  require(!split.data_split.empty(), "{}: no data_split", path);
  return split;
}

}  // namespace sgdrive
