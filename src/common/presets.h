// Presets shipped in configs/<group>/<name>.json, compiled into the binary (cmake/embed_presets.cmake).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace sgdrive {

struct BuiltinPreset {
  std::string group, name, json;
};

const std::vector<BuiltinPreset>& all_builtin_presets();

// The presets of one group (e.g. "world"), in name order.
std::vector<BuiltinPreset> builtin_presets(const std::string& group);
std::vector<std::string> builtin_preset_names(const std::string& group);

// A config's JSON and the name its errors are reported under ("tiny.json" or the file's path).
struct PresetJson {
  nlohmann::json json;
  std::string where;
};

// The built-in preset `name_or_path` of `group`, else the JSON file at that path. Anything else
// fails naming `what` (e.g. "model config") and the built-in names.
PresetJson load_preset_json(const std::string& group, const std::string& name_or_path, const std::string& what);

}  // namespace sgdrive
