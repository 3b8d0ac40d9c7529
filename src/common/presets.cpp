#include "common/presets.h"

#include <algorithm>
#include <filesystem>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "common/config.h"
#include "common/error.h"

namespace sgdrive {

std::vector<BuiltinPreset> builtin_presets(const std::string& group) {
  std::vector<BuiltinPreset> out;
  for (const auto& p : all_builtin_presets())
    if (p.group == group) out.push_back(p);
  return out;
}

std::vector<std::string> builtin_preset_names(const std::string& group) {
  std::vector<std::string> names;
  for (const auto& p : builtin_presets(group)) names.push_back(p.name);
  return names;
}

PresetJson load_preset_json(const std::string& group, const std::string& name_or_path, const std::string& what) {
  for (const auto& p : builtin_presets(group))
    if (p.name == name_or_path) return {nlohmann::json::parse(p.json), p.name + ".json"};
  if (!std::filesystem::exists(name_or_path))
    fail("unknown {} '{}' (built in: {}; or give a path to a JSON file)", what, name_or_path,
         fmt::join(builtin_preset_names(group), ", "));
  nlohmann::json json = read_json_file(name_or_path);
  if (!json.is_object() || !json.contains("base")) return {json, name_or_path};
  // {"base": "tiny", ...}: the built-in preset with the file's other keys merged in (RFC 7386
  // merge patch: objects merge key by key, any other value replaces), so a variant states only
  // what it changes.
  const nlohmann::json& base = json["base"];
  require(base.is_string(), "{}: field 'base' must be the name of a built-in {}", name_or_path, what);
  const auto builtin = builtin_presets(group);
  const auto found = std::find_if(builtin.begin(), builtin.end(), [&](const BuiltinPreset& p) { return p.name == base; });
  require(found != builtin.end(), "{}: field 'base': unknown built-in {} '{}' (built in: {})", name_or_path, what,
          base.get<std::string>(), fmt::join(builtin_preset_names(group), ", "));
  nlohmann::json merged = nlohmann::json::parse(found->json);
  json.erase("base");
  merged.merge_patch(json);
  return {merged, name_or_path};
}

}  // namespace sgdrive
