#include "world/preset.h"

#include <filesystem>

#include "common/presets.h"

namespace sgdrive {

WorldPreset parse_world_preset(const nlohmann::json& json, const std::string& where) {
  ConfigReader r(json, where);
  WorldPreset p;
  r.require("name", p.name);
  r.get("seed", p.seed);
  r.get("annotation_range_m", p.annotation_range_m, 10.0, 200.0);
  r.get("jpeg_quality", p.jpeg_quality, 50, 100);
  ConfigReader splits = r.child("splits");
  for (const char* name : {"train", "test"}) {
    if (!splits.has(name)) continue;
    ConfigReader s = splits.child(name);
    SplitConfig split{name};
    s.get("towns", split.towns, 0, 10000);
    s.get("logs_per_town", split.logs_per_town, 0, 10000);
    s.finish();
    p.splits.push_back(split);
  }
  splits.finish();
  require(!p.splits.empty(), "{}: 'splits' must define train and/or test", where);
  r.section("town", p.town);
  r.section("simulation", p.simulation);
  r.section("sensors", p.sensors);
  r.section("filter", p.filter);
  r.finish();
  return p;
}

WorldPreset load_world_preset(const std::string& name_or_path) {
  for (const auto& preset : builtin_presets("world"))
    if (preset.name == name_or_path) return parse_world_preset(nlohmann::json::parse(preset.json), preset.name + ".json");
  if (std::filesystem::exists(name_or_path)) return parse_world_preset(read_json_file(name_or_path), name_or_path);
  fail("unknown world preset '{}' (built in: {}; or give a path to a JSON file)", name_or_path,
       fmt::join(builtin_world_presets(), ", "));
}

std::vector<std::string> builtin_world_presets() {
  std::vector<std::string> names;
  for (const auto& preset : builtin_presets("world")) names.push_back(preset.name);
  return names;
}

}  // namespace sgdrive
