// A dataset is one SQLite file: maps, logs, frames, sensor blobs, the scene index, the splits and
// generation metadata. Writers build it under a temporary name and rename on commit(), so a killed
// writer never leaves a half-written dataset; readers are safe to use from many threads.
#pragma once

#include <nlohmann/json.hpp>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "scene/frame.h"
#include "scene/map.h"
#include "scene/scene.h"

namespace sgdrive {

// Which sensors to load with a scene. Frame indices are scene-relative (0..13); NAVSIM's agents
// get the 4 history frames.
struct SensorRequest {
  std::vector<std::string> cameras;      // e.g. {"cam_f0"}
  bool lidar = false;
  std::vector<int> frames{0, 1, 2, 3};
  static SensorRequest none() { return {{}, false, {}}; }
};

struct FilteredScene {
  std::string token, log_name, split, reason;
};

// A log serialised and its sensors encoded (JPEG / float32 blobs); built on worker threads.
struct EncodedLog;

class DatasetWriter {
 public:
  explicit DatasetWriter(const std::string& path);
  ~DatasetWriter();  // without commit(): nothing appears at `path`

  // Thread-safe and independent of the writer: call it on worker threads.
  static std::shared_ptr<EncodedLog> encode(const Log& log, const std::string& split, int jpeg_quality = 90);

  void put_map(const Map& map);
  void put_log(const EncodedLog& log);
  void put_scenes(const std::vector<SceneMetadata>& scenes);
  void put_filtered(const std::vector<FilteredScene>& filtered);
  void set_info(const nlohmann::json& info);  // free-form generation metadata
  void commit();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class Dataset {
 public:
  // Throws Error naming the file if it is missing, not an sgdrive dataset, truncated or damaged.
  explicit Dataset(const std::string& path);
  ~Dataset();

  const std::string& path() const;
  std::vector<std::string> splits() const;
  std::vector<std::string> scene_tokens(const std::string& split) const;  // in log / time order
  std::vector<SceneMetadata> scenes(const std::string& split) const;
  Scene scene(const std::string& token, const SensorRequest& sensors = SensorRequest::none()) const;
  std::vector<std::string> log_names(const std::string& split) const;
  Log log(const std::string& name, bool with_sensors = false) const;
  std::shared_ptr<const Map> map(const std::string& name) const;  // cached
  std::vector<FilteredScene> filtered() const;
  nlohmann::json info() const;
  // Per split: agent counts by class name.
  std::map<std::string, std::map<std::string, int64_t>> agent_counts() const;
  // Per sensor name: (width, height) of cameras, mean points per frame for "lidar".
  std::map<std::string, std::string> sensor_summary() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sgdrive
