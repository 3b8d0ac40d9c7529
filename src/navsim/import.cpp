#include "navsim/import.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <mutex>
#include <set>
#include <unordered_set>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/log.h"
#include "common/parallel.h"
#include "common/progress.h"
#include "navsim/nuplan_map.h"
#include "navsim/openscene_log.h"
#include "navsim/pcd.h"
#include "scene/dataset.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;

constexpr size_t kMissingFilesShown = 5;

// The split's log pickles by log name, sorted (NAVSIM iterates the folder in directory order).
std::vector<fs::path> log_files(const NavsimImportOptions& o, NavsimImportSummary& summary) {
  require(fs::is_directory(o.logs_dir), "{}: no such log folder", o.logs_dir);
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(o.logs_dir))
    if (entry.is_regular_file() && entry.path().extension() == ".pkl") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  if (!o.filter.log_names) return files;
  const std::set<std::string> wanted(o.filter.log_names->begin(), o.filter.log_names->end());
  std::set<std::string> present;
  std::vector<fs::path> kept;
  for (const fs::path& f : files)
    if (wanted.count(f.stem().string())) kept.push_back(f), present.insert(f.stem().string());
  for (const std::string& name : wanted)
    if (!present.count(name)) summary.missing_logs.push_back(name);
  if (!summary.missing_logs.empty() && !o.allow_missing_logs)
    fail("{}: log_names: {} of the {} logs it names are not in {} (first: {}); download them, or pass "
         "--allow-missing-logs to import the {} that are there",
         o.filter_name, summary.missing_logs.size(), wanted.size(), o.logs_dir, summary.missing_logs.front(),
         kept.size());
  return kept;
}

// What one worker makes of one log pickle.
struct ImportedLog {
  std::shared_ptr<EncodedLog> encoded;
  std::string location;  // the nuPlan location its map is at
  std::vector<SceneMetadata> scenes;
  std::vector<FilteredScene> filtered;
  int64_t frames = 0, bytes_read = 0;
  std::vector<std::string> scenes_missing_sensors, missing_sensor_files;
};

LidarPointCloud lidar_of(const PointCloud& cloud, const OpenSceneSensors& s, const std::string& path) {
  LidarPointCloud lidar;
  lidar.lidar2ego_rotation = s.lidar2ego_rotation;
  lidar.lidar2ego_translation = s.lidar2ego_translation;
  size_t columns[4];
  const char* names[4] = {"x", "y", "z", "intensity"};
  for (int k = 0; k < 4; ++k) {
    auto c = cloud.field(names[k]);
    require(c.has_value(), "{}: no field '{}'", path, names[k]);
    columns[k] = *c;
  }
  lidar.points.resize(4 * cloud.points);
  for (size_t i = 0; i < cloud.points; ++i)
    for (int k = 0; k < 4; ++k) lidar.points[4 * i + k] = float(cloud.at(i, columns[k]));
  return lidar;
}

// Reads the requested sensors of frame `index` into it; returns false when a file is missing.
bool load_sensors(const NavsimImportOptions& o, const OpenSceneSensors& s, Frame& frame, ImportedLog& out) {
  bool complete = true;
  auto missing = [&](const std::string& path) {
    complete = false;
    if (out.missing_sensor_files.size() < kMissingFilesShown) out.missing_sensor_files.push_back(path);
  };
  for (const std::string& name : o.cameras) {
    auto cam = std::find_if(s.cameras.begin(), s.cameras.end(), [&](const auto& c) { return c.name == name; });
    if (cam == s.cameras.end()) {
      missing(frame.token + " " + name + " (not in the log)");
      continue;
    }
    const fs::path path = fs::path(o.sensors_dir) / cam->path;
    if (!fs::is_regular_file(path)) {
      missing(path.string());
      continue;
    }
    CameraImage image;
    image.name = name;
    image.calibration = cam->calibration;
    image.jpeg = read_file(path.string());
    const ImageInfo info = image_info(image.jpeg, path.string());
    image.calibration.width = info.width;
    image.calibration.height = info.height;
    out.bytes_read += int64_t(image.jpeg.size());
    frame.sensors.cameras.push_back(std::move(image));
  }
  if (o.lidar) {
    const fs::path path = fs::path(o.sensors_dir) / s.lidar_path;
    if (s.lidar_path.empty() || !fs::is_regular_file(path)) {
      missing(path.string());
    } else {
      const std::string bytes = read_file(path.string());
      out.bytes_read += int64_t(bytes.size());
      frame.sensors.lidar = lidar_of(parse_pcd(bytes, path.string()), s, path.string());
    }
  }
  return complete;
}

// Location -> the name its map goes by (nuplan_map_name), for the locations the maps root holds.
using MapNames = std::map<std::string, std::string>;
MapNames map_names(const std::string& maps_root) {
  MapNames names;
  for (const char* location : kNuplanLocations) {
    try {
      names[location] = nuplan_map_name(nuplan_map_file(maps_root, location), location);
    } catch (const Error&) {
      // Reported with the file's name when a log needs this location.
    }
  }
  return names;
}

ImportedLog import_log(const NavsimImportOptions& o, const fs::path& file, const MapNames& names,
                       const std::unordered_set<std::string>* tokens) {
  ImportedLog out;
  const std::string bytes = read_file(file.string());
  out.bytes_read = int64_t(bytes.size());
  OpenSceneLog log = parse_openscene_log(bytes, file.string());
  out.location = log.log.map_name;
  if (auto it = names.find(out.location); it != names.end()) log.log.map_name = it->second;
  out.frames = int64_t(log.log.frames.size());
  // The filter's windows are sgdrive's (import_navsim checks 4 + 10 frames): the route is checked
  // here, after the token list, so that a requested scene without a route is counted as filtered.
  const int n = int(log.log.frames.size());
  std::vector<bool> sensors_needed(size_t(n), false);
  for (const SceneMetadata& window : scene_windows(log.log, o.split, o.filter.interval(), false)) {
    if (tokens && !tokens->count(window.token)) continue;
    if (o.filter.has_route && log.log.frames[size_t(window.first_frame + Scene::kCurrentFrame)].roadblock_ids.empty()) {
      out.filtered.push_back({window.token, log.log.name, o.split, "no route"});
      continue;
    }
    out.scenes.push_back(window);
    for (int k = 0; k < Scene::kNumHistoryFrames; ++k) sensors_needed[size_t(window.first_frame + k)] = true;
  }
  if (!o.sensors_dir.empty()) {
    std::vector<bool> complete(size_t(n), true);
    for (int i = 0; i < n; ++i)
      if (sensors_needed[size_t(i)]) complete[size_t(i)] = load_sensors(o, log.sensors[size_t(i)], log.log.frames[size_t(i)], out);
    for (const SceneMetadata& scene : out.scenes)
      for (int k = 0; k < Scene::kNumHistoryFrames; ++k)
        if (!complete[size_t(scene.first_frame + k)]) {
          out.scenes_missing_sensors.push_back(scene.token);
          break;
        }
  }
  out.encoded = DatasetWriter::encode(log.log, o.split);
  return out;
}

}  // namespace

NavsimImportSummary import_navsim(const NavsimImportOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  require(o.filter.num_history_frames == Scene::kNumHistoryFrames && o.filter.num_future_frames == Scene::kNumFutureFrames,
          "{}: scenes of {} + {} frames; sgdrive's scenes are NAVSIM's navtest/navtrain windows of {} + {}",
          o.filter_name, o.filter.num_history_frames, o.filter.num_future_frames, Scene::kNumHistoryFrames,
          Scene::kNumFutureFrames);
  require(!o.split.empty(), "import: empty split name");
  NavsimImportSummary summary;
  const std::vector<fs::path> files = log_files(o, summary);
  require(!files.empty(), "{}: no log pickles to import{}", o.logs_dir, o.filter.log_names ? " (after log_names)" : "");
  std::unique_ptr<std::unordered_set<std::string>> tokens;
  if (o.filter.tokens) tokens = std::make_unique<std::unordered_set<std::string>>(o.filter.tokens->begin(), o.filter.tokens->end());
  std::unordered_set<std::string> found;

  const int threads = resolve_threads(o.threads);
  spdlog::info("importing {} logs from {} ({}) on {} threads", files.size(), o.logs_dir, o.filter_name, threads);
  const MapNames names = map_names(o.maps_root);
  DatasetWriter writer(o.out);
  std::set<std::string> maps_written;
  Progress progress("import", files.size(), "logs");
  const size_t chunk = size_t(threads) * 2;
  bool stop = false;
  for (size_t begin = 0; begin < files.size() && !stop; begin += chunk) {
    const size_t end = std::min(files.size(), begin + chunk);
    std::vector<ImportedLog> logs(end - begin);
    parallel_for(logs.size(), threads, [&](size_t i) {
      logs[i] = import_log(o, files[begin + i], names, tokens.get());
      progress.advance();
    });
    for (ImportedLog& log : logs) {
      if (o.filter.max_scenes && summary.scenes + int64_t(log.scenes.size()) >= *o.filter.max_scenes) {
        log.scenes.resize(size_t(*o.filter.max_scenes - summary.scenes));
        stop = true;  // NAVSIM stops loading at max_scenes
      }
      if (maps_written.insert(log.location).second)
        writer.put_map(*read_nuplan_map(nuplan_map_file(o.maps_root, log.location), log.location));
      writer.put_log(*log.encoded);
      writer.put_scenes(log.scenes);
      writer.put_filtered(log.filtered);
      summary.logs++;
      summary.frames += log.frames;
      summary.scenes += int64_t(log.scenes.size());
      summary.bytes_read += log.bytes_read;
      summary.scenes_missing_sensors.insert(summary.scenes_missing_sensors.end(), log.scenes_missing_sensors.begin(),
                                            log.scenes_missing_sensors.end());
      for (const std::string& p : log.missing_sensor_files)
        if (summary.missing_sensor_files.size() < kMissingFilesShown) summary.missing_sensor_files.push_back(p);
      for (const FilteredScene& s : log.filtered) summary.filtered[s.reason]++;
      for (const SceneMetadata& s : log.scenes) found.insert(s.token);
      for (const FilteredScene& s : log.filtered) found.insert(s.token);
      if (stop) break;
    }
  }
  progress.finish();
  if (tokens && !stop)
    for (const std::string& t : *o.filter.tokens)
      if (!found.count(t)) summary.missing_tokens.push_back(t);
  writer.set_info({{"generator", "sgdrive import-navsim"},
                   {"logs_dir", o.logs_dir},
                   {"maps_root", o.maps_root},
                   {"sensors_dir", o.sensors_dir},
                   {"scene_filter", o.filter_name},
                   {"split", o.split},
                   {"logs", summary.logs},
                   {"scenes", summary.scenes},
                   {"missing_logs", summary.missing_logs.size()},
                   {"missing_tokens", summary.missing_tokens.size()},
                   {"scenes_missing_sensors", summary.scenes_missing_sensors}});  // the tokens
  writer.commit();
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  summary.out_bytes = int64_t(fs::file_size(o.out));
  return summary;
}

}  // namespace sgdrive
