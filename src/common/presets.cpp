#include "common/presets.h"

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
  return {read_json_file(name_or_path), name_or_path};
}

}  // namespace sgdrive
