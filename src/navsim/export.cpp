#include "navsim/export.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>
#include <set>

#include <unistd.h>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/log.h"
#include "common/progress.h"
#include "navsim/gpkg_writer.h"
#include "navsim/nuplan_map.h"
#include "navsim/openscene_writer.h"
#include "navsim/pcd.h"
#include "scene/dataset.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;

// The UTM zone each nuPlan location lies in (the zone its map.gpkg's meta names).
int location_epsg(const std::string& location) {
  if (location == "us-nv-las-vegas-strip") return 32611;
  if (location == "us-pa-pittsburgh-hazelwood") return 32617;
  if (location == "us-ma-boston") return 32619;
  return 32648;  // sg-one-north
}

// A scene filter selecting exactly the split's scenes (4 + 10 frames, one window per frame).
std::string scene_filter_yaml(const std::vector<std::string>& logs, const std::vector<std::string>& tokens) {
  std::string out =
      "_target_: navsim.common.dataclasses.SceneFilter\n_convert_: 'all'\n\n"
      "num_history_frames: 4\nnum_future_frames: 10\nframe_interval: 1\nhas_route: true\n\nmax_scenes: null\n";
  out += "log_names:\n";
  for (const std::string& l : logs) out += "  - '" + l + "'\n";
  out += "tokens:\n";
  for (const std::string& t : tokens) out += "  - '" + t + "'\n";
  return out;
}

struct Part {
  fs::path dir;
  std::map<std::string, std::string> location_of;  // map name -> nuPlan location
};

std::vector<float> pcd_values(const LidarPointCloud& lidar) {
  // OpenScene's merged clouds have six fields; sgdrive has no ring or LiDAR id: 0.
  std::vector<float> values;
  values.reserve(lidar.size() * 6);
  for (size_t i = 0; i < lidar.size(); ++i) {
    for (int k = 0; k < 4; ++k) values.push_back(lidar.points[4 * i + size_t(k)]);
    values.push_back(0), values.push_back(0);
  }
  return values;
}

void write_log(const Log& log, const std::string& split, const Part& part, bool sensors, NavsimExportSummary& s) {
  OpenSceneWriteOptions o;
  o.map_location = part.location_of.at(log.map_name);
  o.lidar = sensors;
  const fs::path logs_dir = part.dir / "navsim_logs" / split;
  fs::create_directories(logs_dir);
  const std::string pickle = openscene_log_pickle(log, o);
  write_file_atomic((logs_dir / (log.name + ".pkl")).string(), pickle);
  s.bytes += int64_t(pickle.size());
  if (!sensors) return;
  const fs::path blobs = part.dir / "sensor_blobs" / split / log.name;
  for (const Frame& f : log.frames) {
    for (const CameraImage& cam : f.sensors.cameras) {
      const fs::path dir = blobs / camera_folder(cam.name);
      fs::create_directories(dir);
      write_file_atomic((dir / (f.token + ".jpg")).string(), cam.jpeg);
      s.sensor_files++, s.bytes += int64_t(cam.jpeg.size());
    }
    if (f.sensors.lidar) {
      const fs::path dir = blobs / "MergedPointCloud";
      fs::create_directories(dir);
      const std::string pcd = pcd_binary({"x", "y", "z", "intensity", "ring", "lidar_info"}, pcd_values(*f.sensors.lidar));
      write_file_atomic((dir / (f.token + ".pcd")).string(), pcd);
      s.sensor_files++, s.bytes += int64_t(pcd.size());
    }
  }
}

// All four locations, with an empty map where the part has none: nuPlan's GPKGMapsDB opens every
// location's lane connectors when it starts (docs/reference/navsim.md §11.2).
void write_maps(const Dataset& data, const Part& part) {
  const fs::path root = part.dir / "maps";
  nlohmann::json index = nlohmann::json::object();
  std::map<std::string, std::string> map_at;  // location -> map name
  for (const auto& [name, location] : part.location_of) map_at[location] = name;
  for (const char* location : kNuplanLocations) {
    index[location] = {{"version", "nuplan-maps-v1.0"}, {"layers", nlohmann::json::object()}};
    const fs::path file = root / location / "nuplan-maps-v1.0" / "map.gpkg";
    fs::create_directories(file.parent_path());
    Map empty;
    empty.name = location;
    empty.finalize();
    const auto it = map_at.find(location);
    write_nuplan_map(it != map_at.end() ? *data.map(it->second) : empty, file.string(), location_epsg(location));
  }
  write_file_atomic((root / (std::string(kNuplanMapVersion) + ".json")).string(), index.dump(2) + "\n");
}

}  // namespace

NavsimExportSummary export_navsim(const NavsimExportOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  const Dataset data(o.data);
  std::vector<std::string> splits = o.splits.empty() ? data.splits() : o.splits;
  for (const std::string& split : splits) data.scene_tokens(split);  // an unknown split is an Error now
  require(!fs::exists(o.out), "{}: already exists (export-navsim writes a new folder)", o.out);

  // Which maps the exported logs drive on, in order of name.
  std::set<std::string> map_names;
  std::map<std::string, std::vector<std::string>> logs_of;  // split -> log names
  for (const std::string& split : splits)
    for (const std::string& name : data.log_names(split)) {
      logs_of[split].push_back(name);
      map_names.insert(data.log(name).map_name);
    }
  const std::vector<std::string> maps(map_names.begin(), map_names.end());
  NavsimExportSummary s;
  s.parts = int((maps.size() + 3) / 4);

  const fs::path temp = o.out + ".tmp-" + std::to_string(::getpid());
  fs::remove_all(temp);
  std::vector<Part> parts(size_t(std::max(s.parts, 1)));
  for (size_t p = 0; p < parts.size(); ++p)
    parts[p].dir = s.parts > 1 ? temp / fmt::format("part-{:02d}", p) : temp;
  for (size_t i = 0; i < maps.size(); ++i) parts[i / 4].location_of[maps[i]] = kNuplanLocations[i % 4];
  auto part_of = [&](const std::string& map_name) -> const Part& {
    const size_t i = size_t(std::find(maps.begin(), maps.end(), map_name) - maps.begin());
    return parts[i / 4];
  };

  try {
    for (const Part& part : parts) write_maps(data, part);
    size_t total = 0;
    for (const auto& [split, logs] : logs_of) total += logs.size();
    Progress progress("export", total, "logs");
    for (const auto& [split, logs] : logs_of) {
      std::map<const Part*, std::vector<std::string>> part_logs, part_tokens;
      for (const std::string& name : logs) {
        const Log log = data.log(name, o.sensors, true);
        const Part& part = part_of(log.map_name);
        write_log(log, split, part, o.sensors, s);
        part_logs[&part].push_back(name);
        s.logs++, s.frames += int64_t(log.frames.size());
        progress.advance();
      }
      for (const SceneMetadata& scene : data.scenes(split)) part_tokens[&part_of(scene.map_name)].push_back(scene.token);
      for (const auto& [part, names] : part_logs) {
        const fs::path dir = part->dir / "scene_filter";
        fs::create_directories(dir);
        const std::vector<std::string>& tokens = part_tokens[part];
        write_file_atomic((dir / (split + ".yaml")).string(), scene_filter_yaml(names, tokens));
        s.scenes += int64_t(tokens.size());
      }
    }
    progress.finish();
    fs::rename(temp, o.out);
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(temp, ignored);
    throw;
  }
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return s;
}

}  // namespace sgdrive
