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
  const auto builtin = builtin_presets(group);
  const auto named = std::find_if(builtin.begin(), builtin.end(), [&](const BuiltinPreset& p) { return p.name == name_or_path; });
  nlohmann::json json;
  std::string where = name_or_path;
  if (named != builtin.end()) {
    json = nlohmann::json::parse(named->json);
    where = named->name + ".json";
  } else {
    if (!std::filesystem::exists(name_or_path))
      fail("unknown {} '{}' (built in: {}; or give a path to a JSON file)", what, name_or_path,
           fmt::join(builtin_preset_names(group), ", "));
    json = read_json_file(name_or_path);
  }
  if (!json.is_object() || !json.contains("base")) return {json, where};
  // {"base": "tiny", ...}: the built-in preset with the file's other keys merged in (RFC 7386
  // merge patch: objects merge key by key, any other value replaces), so a variant states only
  // what it changes. Built-in variants (the run config tiny-bench) are written the same way.
  const nlohmann::json& base = json["base"];
  require(base.is_string(), "{}: field 'base' must be the name of a built-in {}", where, what);
  const auto found = std::find_if(builtin.begin(), builtin.end(), [&](const BuiltinPreset& p) { return p.name == base; });
  require(found != builtin.end(), "{}: field 'base': unknown built-in {} '{}' (built in: {})", where, what,
          base.get<std::string>(), fmt::join(builtin_preset_names(group), ", "));
  nlohmann::json merged = nlohmann::json::parse(found->json);
  require(!merged.contains("base"), "{}: field 'base': built-in {} '{}' is itself a variant", where, what,
          base.get<std::string>());
  json.erase("base");
  merged.merge_patch(json);
  return {merged, where};
}

}  // namespace sgdrive
