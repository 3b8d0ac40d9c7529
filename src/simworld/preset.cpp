#include "simworld/preset.h"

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
  PresetJson source = load_preset_json("world", name_or_path, "world preset");
  return parse_world_preset(source.json, source.where);
}

std::vector<std::string> builtin_world_presets() { return builtin_preset_names("world"); }

}  // namespace sgdrive
