// sgdrive import-navsim: a NAVSIM download (OpenScene logs, nuPlan maps, sensor blobs) -> one data
// set (navsim/import.h), laid out and named as NAVSIM's devkit expects them.
#include <fmt/format.h>

#include <cstdlib>
#include <filesystem>

#include "cli/commands.h"
#include "common/error.h"
#include "navsim/import.h"

namespace sgdrive::cli {
namespace {

namespace fs = std::filesystem;

struct ImportRequest {
  std::string logs, maps, sensors, split, devkit, out, cameras = "cam_f0";
  bool lidar = false, allow_missing_logs = false;
  int threads = 0;
};

std::string environment(const char* name) {
  const char* v = std::getenv(name);
  return v ? v : "";
}

// The devkit's config folder of split definitions.
fs::path split_configs(const std::string& devkit) {
  require(!devkit.empty(), "--split by name needs NAVSIM's devkit: pass --devkit DIR or set NAVSIM_DEVKIT_ROOT "
                           "(or give the scene filter yaml itself)");
  return fs::path(devkit) / "navsim" / "planning" / "script" / "config" / "common" / "train_test_split";
}

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= text.size()) {
    size_t comma = text.find(',', start);
    if (comma == std::string::npos) comma = text.size();
    if (comma > start) out.push_back(text.substr(start, comma - start));
    start = comma + 1;
  }
  return out;
}

void run_import(const ImportRequest& r) {
  NavsimImportOptions o;
  std::string data_split;
  if (r.split.empty()) {
    o.filter.frame_interval = std::nullopt;  // NAVSIM's all_scenes filter
    o.filter_name = "all scenes (non-overlapping windows with a route)";
  } else if (fs::path(r.split).extension() == ".yaml" || fs::path(r.split).extension() == ".yml") {
    o.filter = read_scene_filter(r.split);
    o.filter_name = r.split;
    o.split = fs::path(r.split).stem().string();
  } else {
    const fs::path configs = split_configs(r.devkit.empty() ? environment("NAVSIM_DEVKIT_ROOT") : r.devkit);
    const NavsimSplit split = read_train_test_split((configs / (r.split + ".yaml")).string());
    o.filter_name = (configs / "scene_filter" / (split.scene_filter + ".yaml")).string();
    o.filter = read_scene_filter(o.filter_name);
    o.split = r.split;
    data_split = split.data_split;
  }
  const std::string data_root = environment("OPENSCENE_DATA_ROOT");
  o.logs_dir = r.logs;
  if (o.logs_dir.empty()) {
    require(!data_root.empty() && !data_split.empty(),
            "--logs DIR is needed (or OPENSCENE_DATA_ROOT with a --split the devkit names)");
    o.logs_dir = (fs::path(data_root) / "navsim_logs" / data_split).string();
  }
  o.maps_root = r.maps.empty() ? environment("NUPLAN_MAPS_ROOT") : r.maps;
  require(!o.maps_root.empty(), "--maps DIR is needed (or NUPLAN_MAPS_ROOT)");
  if (o.split.empty()) o.split = fs::path(o.logs_dir).filename().string();
  o.sensors_dir = r.sensors;
  o.cameras = split_list(r.cameras);
  o.lidar = r.lidar;
  o.allow_missing_logs = r.allow_missing_logs;
  o.out = r.out;
  o.threads = r.threads;

  const NavsimImportSummary s = import_navsim(o);
  fmt::print("wrote {} ({:.1f} MB) in {:.1f} s: split '{}', {} logs, {} frames, {} scenes; {:.0f} scenes/s, {:.1f} MB/s read\n",
             o.out, s.out_bytes / 1e6, s.seconds, o.split, s.logs, s.frames, s.scenes,
             s.scenes / std::max(s.seconds, 1e-9), s.bytes_read / 1e6 / std::max(s.seconds, 1e-9));
  for (const auto& [reason, n] : s.filtered) fmt::print("  {} windows dropped: {}\n", n, reason);
  if (!s.missing_logs.empty())
    fmt::print("  warning: {} logs the filter names are missing from {} (first: {}): their scenes are not imported\n",
               s.missing_logs.size(), o.logs_dir, s.missing_logs.front());
  if (!s.missing_tokens.empty())
    fmt::print("  warning: {} of the filter's {} tokens were found in no window (first: {})\n", s.missing_tokens.size(),
               o.filter.tokens->size(), s.missing_tokens.front());
  if (!s.scenes_missing_sensors.empty()) {
    fmt::print("  warning: {} scenes lack a requested sensor file (listed in the data set's info); they serve "
               "metric-only use. First missing:\n",
               s.scenes_missing_sensors.size());
    for (const std::string& p : s.missing_sensor_files) fmt::print("    {}\n", p);
  }
}

}  // namespace

void add_import_navsim(CLI::App& app) {
  auto r = std::make_shared<ImportRequest>();
  CLI::App* cmd = app.add_subcommand(
      "import-navsim",
      "Import a NAVSIM download (OpenScene log pickles, nuPlan GeoPackage maps, sensor blobs) into one data set");
  cmd->footer(
      "Layout as NAVSIM's devkit expects it: OPENSCENE_DATA_ROOT/navsim_logs/<split>/*.pkl,\n"
      "OPENSCENE_DATA_ROOT/sensor_blobs/<split>/<log>/<CAM_xx|MergedPointCloud>/, and\n"
      "NUPLAN_MAPS_ROOT/nuplan-maps-v1.0.json with NUPLAN_MAPS_ROOT/<location>/<version>/map.gpkg.\n"
      "Example: sgdrive import-navsim --split navtest --sensors $OPENSCENE_DATA_ROOT/sensor_blobs/test "
      "--out navtest.sqlite");
  cmd->add_option("--logs", r->logs,
                  "Folder of the split's log pickles (default: OPENSCENE_DATA_ROOT/navsim_logs/<data_split>)");
  cmd->add_option("--maps", r->maps, "nuPlan maps root (default: NUPLAN_MAPS_ROOT)");
  cmd->add_option("--sensors", r->sensors,
                  "The split's sensor_blobs folder: copy the requested sensors of the kept scenes' history frames "
                  "(default: no sensors, enough for evaluate with non-visual agents)");
  cmd->add_option("--cameras", r->cameras, "Cameras to copy with --sensors, comma-separated")->capture_default_str();
  cmd->add_flag("--lidar", r->lidar, "Copy the merged LiDAR point clouds too (with --sensors)");
  cmd->add_option("--split", r->split,
                  "A devkit split name (navtest, navtrain, navmini, mini, ...; needs --devkit or NAVSIM_DEVKIT_ROOT) "
                  "or a scene filter yaml; default: every non-overlapping window with a route");
  cmd->add_option("--devkit", r->devkit, "NAVSIM devkit checkout (default: NAVSIM_DEVKIT_ROOT)");
  cmd->add_flag("--allow-missing-logs", r->allow_missing_logs,
                "Import what is there when the filter names logs that are not downloaded (reported, not an error)");
  cmd->add_option("--out", r->out, "Output data set file (SQLite); written atomically")->required();
  cmd->add_option("--threads", r->threads, "Worker threads (0 = all cores)")->check(CLI::Range(0, 1024))->capture_default_str();
  cmd->callback([r] { run_import(*r); });
}

}  // namespace sgdrive::cli
