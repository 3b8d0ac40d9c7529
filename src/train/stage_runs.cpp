#include "train/stage_runs.h"

#include <filesystem>
#include <nlohmann/json.hpp>

#include "common/atomic_file.h"
#include "common/config.h"
#include "common/error.h"

namespace sgdrive {

namespace fs = std::filesystem;

std::string world_run_of(const std::string& planner_run) {
  const std::string path = (fs::path(planner_run) / "world.json").string();
  const nlohmann::json json = read_json_file(path);
  require(json.is_object() && json.contains("world_run") && json["world_run"].is_string(),
          "{}: expected {{\"world_run\": \"<stage-1 run folder>\"}}", path);
  return json["world_run"].get<std::string>();
}

void link_world_run(const std::string& out, const std::string& world_run) {
  fs::create_directories(out);
  const std::string absolute = fs::absolute(world_run).lexically_normal().string();
  if (fs::exists(fs::path(out) / "world.json")) {
    require(world_run_of(out) == absolute, "{}: the run was trained on the stage-1 run {}, not {}", out,
            world_run_of(out), absolute);
    return;
  }
  write_file_atomic((fs::path(out) / "world.json").string(), nlohmann::json{{"world_run", absolute}}.dump(2) + "\n");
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
