// A dataset is one SQLite file: maps, logs, frames, sensor blobs, the scene index, the splits and
// generation metadata. Writers build it under a temporary name and rename on commit(), so a killed
// writer never leaves a half-written dataset; readers are safe to use from many threads.
//
// Tables (format 'sgdrive-dataset', version 1):
//   meta(key, value)                      format, version, info (JSON)
//   map(name, data)                       encode_map() blob (scene/serialize.h)
//   log(id, name, map_name, vehicle_name, split, num_frames, first_frame_id)
//   frame(id, log_id, idx, token, timestamp_us, data)   a log's frames have consecutive ids
//   sensor(frame_id, name, kind, calibration, data)     kind 'camera': JPEG; 'lidar': float32 N x 4
//   scene(token, log_name, split, first_frame)          the window's current frame has the token
//   filtered(token, log_name, split, reason)
//   agent_count(split, class, count)      annotated boxes over all frames of the split's logs
//   sensor_stat(name, kind, frames, sizes, points)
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

// Not thread-safe except encode(): one thread puts, workers encode. Logs must be put before the
// scenes that refer to them; every check (duplicate names and tokens, scene windows, the scene
// token being the window's current frame token) fails before anything is written.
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

// Read-only, every method safe to call from many threads at once: each call borrows a connection
// from a small pool (opened SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX, one per concurrent caller,
// kept for reuse), so readers never serialise on one connection.
class Dataset {
 public:
  // Throws Error naming the file if it is missing, not an sgdrive dataset, truncated or damaged.
  explicit Dataset(const std::string& path);
  ~Dataset();

  const std::string& path() const;
  std::vector<std::string> splits() const;  // sorted; splits of logs and of scenes
  // Ordered by log name, then first frame; an unknown split is an Error listing the known ones.
  std::vector<std::string> scene_tokens(const std::string& split) const;
  std::vector<SceneMetadata> scenes(const std::string& split) const;
  // A requested camera or LiDAR missing from a requested frame is an Error.
  Scene scene(const std::string& token, const SensorRequest& sensors = SensorRequest::none()) const;
  std::vector<std::string> log_names(const std::string& split) const;  // sorted
  // With keep_jpeg, cameras carry the JPEG as stored (CameraImage::jpeg) instead of decoded pixels:
  // what an export copies byte for byte.
  Log log(const std::string& name, bool with_sensors = false, bool keep_jpeg = false) const;
  std::shared_ptr<const Map> map(const std::string& name) const;  // cached
  std::vector<FilteredScene> filtered() const;
  nlohmann::json info() const;
  // Per split: annotated boxes over all frames, by class name (every class, zeros included).
  std::map<std::string, std::map<std::string, int64_t>> agent_counts() const;
  // Per sensor name: (width, height) of cameras, mean points per frame for "lidar".
  std::map<std::string, std::string> sensor_summary() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sgdrive
