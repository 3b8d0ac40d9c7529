#include "train/stage_runs.h"

#include <filesystem>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/config.h"
#include "common/error.h"

namespace sgdrive {

namespace fs = std::filesystem;

std::string linked_run(const std::string& run, const std::string& file, const std::string& key) {
  const std::string path = (fs::path(run) / file).string();
  const nlohmann::json json = read_json_file(path);
  require(json.is_object() && json.contains(key) && json[key].is_string(), "{}: expected {{\"{}\": \"<run folder>\"}}",
          path, key);
  return json[key].get<std::string>();
}

void link_run(const std::string& out, const std::string& file, const std::string& key, const std::string& linked) {
  fs::create_directories(out);
  const std::string absolute = fs::absolute(linked).lexically_normal().string();
  if (fs::exists(fs::path(out) / file)) {
    const std::string existing = linked_run(out, file, key);
    require(existing == absolute, "{}: the run was started from {}, not {}", (fs::path(out) / file).string(), existing,
            absolute);
    return;
  }
  write_file_atomic((fs::path(out) / file).string(), nlohmann::json{{key, absolute}}.dump(2) + "\n");
}

std::string world_run_of(const std::string& planner_run) { return linked_run(planner_run, "world.json", "world_run"); }

void link_world_run(const std::string& out, const std::string& world_run) {
  link_run(out, "world.json", "world_run", world_run);
}

std::string stage_config_path(const std::string& given, const std::string& out, const std::string& world_run,
                              const std::string& section, bool optional) {
  if (!given.empty()) return given;
  const std::string path = (fs::path(out) / (section + ".json")).string();
  if (fs::exists(path)) return path;
  const std::string run_config = (fs::path(world_run) / "config.json").string();
  const nlohmann::json run = read_json_file(run_config);
  const bool has = run.is_object() && run.contains(section);
  require(has || optional, "{}: no \"{}\" section; pass --config", run_config, section);
  write_file_atomic(path, (has ? run[section] : nlohmann::json::object()).dump(2) + "\n");
  return path;
}

}  // namespace sgdrive
