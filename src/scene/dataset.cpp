#include "scene/dataset.h"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <unordered_map>

#include "common/atomic_file.h"
#include "common/config.h"
#include "common/error.h"
#include "scene/serialize.h"
#include "scene/sqlite.h"

namespace sgdrive {

namespace {

constexpr const char* kFormat = "sgdrive-dataset";
constexpr int64_t kVersion = 2;  // 2: camera JPEGs are checksummed (scene/serialize.h)
constexpr const char* kLidarName = "lidar";
constexpr const char* kCameraKind = "camera";
constexpr const char* kLidarKind = "lidar";

// Bigger pages than SQLite's 4 KiB default: a frame blob (a few KiB) fits in one page and a
// sensor blob is a 4x shorter overflow chain, read page by page. (On the 2-core dev machine write
// and read speed were within noise of 4 KiB pages.)
constexpr int kPageSize = 16384;

const char* const kSchema = R"sql(
CREATE TABLE meta(key TEXT PRIMARY KEY, value);
CREATE TABLE map(name TEXT PRIMARY KEY, data BLOB NOT NULL);
CREATE TABLE log(id INTEGER PRIMARY KEY, name TEXT UNIQUE NOT NULL, map_name TEXT NOT NULL,
                 vehicle_name TEXT NOT NULL, split TEXT NOT NULL, num_frames INTEGER NOT NULL,
                 first_frame_id INTEGER NOT NULL);
CREATE TABLE frame(id INTEGER PRIMARY KEY, log_id INTEGER NOT NULL, idx INTEGER NOT NULL,
                   token TEXT NOT NULL, timestamp_us INTEGER NOT NULL, data BLOB NOT NULL);
CREATE TABLE sensor(frame_id INTEGER NOT NULL, name TEXT NOT NULL, kind TEXT NOT NULL,
                    calibration BLOB NOT NULL, data BLOB NOT NULL);
CREATE TABLE scene(token TEXT PRIMARY KEY, log_name TEXT NOT NULL, split TEXT NOT NULL,
                   first_frame INTEGER NOT NULL);
CREATE TABLE filtered(token TEXT NOT NULL, log_name TEXT NOT NULL, split TEXT NOT NULL, reason TEXT NOT NULL);
CREATE TABLE agent_count(split TEXT NOT NULL, class TEXT NOT NULL, count INTEGER NOT NULL,
                         PRIMARY KEY(split, class));
CREATE TABLE sensor_stat(name TEXT PRIMARY KEY, kind TEXT NOT NULL, frames INTEGER NOT NULL,
                         sizes TEXT NOT NULL, points INTEGER NOT NULL);
)sql";

// Built after the bulk inserts (cheaper than maintaining them row by row).
const char* const kIndices = R"sql(
CREATE UNIQUE INDEX frame_token ON frame(token);
CREATE UNIQUE INDEX sensor_key ON sensor(frame_id, name);
CREATE INDEX scene_order ON scene(split, log_name, first_frame);
)sql";

// ---- Opening checks ----

uint32_t big_endian(const unsigned char* p, int bytes) {
  uint32_t v = 0;
  for (int i = 0; i < bytes; ++i) v = (v << 8) | p[i];
  return v;
}

// The 100-byte SQLite header (sqlite.org/fileformat.html §1.3): magic string, page size at 16,
// change counter at 24, page count at 28, valid when the "version-valid-for" at 92 matches the
// change counter. A file shorter than its page count says was truncated.
void check_file_header(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) fail("{}: no such dataset file", path);
  uintmax_t size = std::filesystem::file_size(path, ec);
  unsigned char header[100] = {};
  std::ifstream f(path, std::ios::binary);
  f.read(reinterpret_cast<char*>(header), sizeof header);
  if (f.gcount() != sizeof header || std::memcmp(header, "SQLite format 3", 16) != 0)
    fail("{}: not an sgdrive dataset (not an SQLite database)", path);
  uint64_t page_size = big_endian(header + 16, 2);
  if (page_size == 1) page_size = 65536;
  uint64_t pages = big_endian(header + 28, 4);
  bool count_valid = big_endian(header + 24, 4) == big_endian(header + 92, 4);
  if (count_valid && size < page_size * pages)
    fail("{}: truncated dataset file ({} bytes, its header says {})", path, size, page_size * pages);
}

void check_meta(SqliteConnection& c) {
  if (!c.has_table("meta")) fail("{}: not an sgdrive dataset (no meta table)", c.path());
  Query q(c, "SELECT value FROM meta WHERE key = 'format'");
  if (!q.step() || q.text(0) != kFormat) fail("{}: not an sgdrive dataset (format is not '{}')", c.path(), kFormat);
  Query v(c, "SELECT value FROM meta WHERE key = 'version'");
  int64_t version = v.step() ? v.i64(0) : 0;
  if (version != kVersion)
    fail("{}: dataset format version {}, this build reads version {}", c.path(), version, kVersion);
}

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

}  // namespace

// ---- Encoding (worker threads) ----

struct EncodedLog {
  struct EncodedFrame {
    std::string token;
    int64_t timestamp_us = 0;
    std::string data;
  };
  struct EncodedSensor {
    int frame = 0;
    std::string name, kind, calibration, data;
    int width = 0, height = 0;  // cameras
    int64_t points = 0;         // LiDAR
  };
  std::string name, map_name, vehicle_name, split;
  std::vector<EncodedFrame> frames;
  std::vector<EncodedSensor> sensors;
  std::map<std::string, int64_t> agent_counts;  // class name -> boxes over all frames
};

namespace {

void encode_sensors(const Frame& frame, int index, const std::string& what, int jpeg_quality, EncodedLog& out) {
  std::set<std::string> names;
  for (const CameraImage& cam : frame.sensors.cameras) {
    std::string cam_what = fmt::format("{} camera '{}'", what, cam.name);
    require(!cam.name.empty() && cam.name != kLidarName, "{}: invalid camera name", cam_what);
    require(names.insert(cam.name).second, "{}: camera appears twice", cam_what);
    if (!cam.jpeg.empty()) {
      const ImageInfo info = image_info(cam.jpeg, cam_what);
      out.sensors.push_back({index, cam.name, kCameraKind, encode_calibration(cam.calibration, cam.jpeg, cam_what),
                             cam.jpeg, info.width, info.height, 0});
      continue;
    }
    const Image& im = cam.image;
    require(!im.empty() && (im.channels == 1 || im.channels == 3) &&
                im.pixels.size() == size_t(im.width) * im.height * im.channels,
            "{}: invalid image ({}x{}x{}, {} bytes)", cam_what, im.width, im.height, im.channels, im.pixels.size());
    std::string jpeg = encode_jpeg(im, jpeg_quality);
    std::string calibration = encode_calibration(cam.calibration, jpeg, cam_what);
    out.sensors.push_back({index, cam.name, kCameraKind, std::move(calibration), std::move(jpeg), im.width, im.height, 0});
  }
  if (const auto& lidar = frame.sensors.lidar) {
    std::string lidar_what = what + " lidar";
    out.sensors.push_back({index, kLidarName, kLidarKind, encode_lidar_calibration(*lidar, lidar_what),
                           encode_lidar_points(*lidar, lidar_what), 0, 0, static_cast<int64_t>(lidar->size())});
  }
}

}  // namespace

std::shared_ptr<EncodedLog> DatasetWriter::encode(const Log& log, const std::string& split, int jpeg_quality) {
  require(!log.name.empty() && !log.map_name.empty() && !split.empty(),
          "log '{}': log name, map name and split must be non-empty", log.name);
  require(jpeg_quality >= 1 && jpeg_quality <= 100, "log {}: JPEG quality {} is out of range [1, 100]", log.name,
          jpeg_quality);
  auto out = std::make_shared<EncodedLog>();
  out->name = log.name;
  out->map_name = log.map_name;
  out->vehicle_name = log.vehicle_name;
  out->split = split;
  for (size_t i = 0; i < log.frames.size(); ++i) {
    const Frame& f = log.frames[i];
    std::string what = fmt::format("log {} frame {} ({})", log.name, i, f.token);
    require(!f.token.empty(), "{}: empty token", what);
    out->frames.push_back({f.token, f.timestamp_us, encode_frame(f, what)});
    encode_sensors(f, static_cast<int>(i), what, jpeg_quality, *out);
    for (const Annotation& a : f.annotations) out->agent_counts[to_string(a.cls)] += 1;
  }
  return out;
}

// ---- Writer ----

struct DatasetWriter::Impl {
  struct LogEntry {
    std::string map_name;
    int num_frames = 0;
  };
  struct SensorStat {
    std::string kind;
    int64_t frames = 0, points = 0;
    std::set<std::pair<int, int>> sizes;
  };

  AtomicPath file;
  std::unique_ptr<SqliteConnection> db;
  std::set<std::string> maps, scene_tokens;
  std::map<std::string, LogEntry> logs;
  std::unordered_map<std::string, std::pair<std::string, int>> frame_at;  // token -> (log, index)
  int64_t next_frame_id = 0;
  std::map<std::string, std::map<std::string, int64_t>> agent_counts;  // split -> class -> count
  std::map<std::string, SensorStat> sensor_stats;
  nlohmann::json info = nlohmann::json::object();
  bool committed = false;
  // Set while rows are being inserted: a failure part-way (disk full) leaves the file unfit to
  // commit, since journal_mode=OFF cannot roll back.
  bool broken = false;

  explicit Impl(const std::string& path)
      : file(path),
        db(std::make_unique<SqliteConnection>(path, file.temp_path(),
                                        SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX, "dataset")) {
    // Safe without a journal or fsync: an unfinished file is never renamed into place.
    db->exec(fmt::format("PRAGMA page_size = {}; PRAGMA journal_mode = OFF; PRAGMA synchronous = OFF; "
                        "PRAGMA cache_size = -65536;",
                        kPageSize));
    db->exec(kSchema);
    db->exec("BEGIN");
  }

  const std::string& path() const { return file.target(); }

  template <typename Body>
  void inserting(Body&& body) {
    require(!committed, "{}: dataset already committed", path());
    require(!broken, "{}: an earlier write failed; the dataset cannot be completed", path());
    broken = true;
    body();
    broken = false;
  }

  void check_new_log(const EncodedLog& log) const {
    require(!logs.count(log.name), "{}: log {} put twice", path(), log.name);
    for (size_t i = 0; i < log.frames.size(); ++i) {
      auto it = frame_at.find(log.frames[i].token);
      require(it == frame_at.end(), "{}: log {} frame {}: token {} already used by log {} frame {}", path(), log.name,
              i, log.frames[i].token, it == frame_at.end() ? "" : it->second.first,
              it == frame_at.end() ? 0 : it->second.second);
    }
    std::set<std::string> tokens;
    for (const auto& f : log.frames)
      require(tokens.insert(f.token).second, "{}: log {}: frame token {} appears twice", path(), log.name, f.token);
  }

  void check_scene(const SceneMetadata& s) const {
    auto log = logs.find(s.log_name);
    require(log != logs.end(), "{}: scene {}: log {} was not put before its scenes", path(), s.token, s.log_name);
    require(!s.split.empty(), "{}: scene {}: empty split", path(), s.token);
    require(s.map_name == log->second.map_name, "{}: scene {}: map '{}' but log {} uses '{}'", path(), s.token,
            s.map_name, s.log_name, log->second.map_name);
    require(s.first_frame >= 0 && s.first_frame + Scene::kNumFrames <= log->second.num_frames,
            "{}: scene {}: window at frame {} does not fit log {} ({} frames)", path(), s.token, s.first_frame,
            s.log_name, log->second.num_frames);
    auto current = frame_at.find(s.token);
    require(current != frame_at.end() && current->second.first == s.log_name &&
                current->second.second == s.first_frame + Scene::kCurrentFrame,
            "{}: scene {}: the token is not that of frame {} of log {}", path(), s.token,
            s.first_frame + Scene::kCurrentFrame, s.log_name);
    require(!scene_tokens.count(s.token), "{}: scene {} put twice", path(), s.token);
  }

  void write_summaries() {
    for (const auto& [split, counts] : agent_counts)
      for (int c = 0; c < kNumAgentClasses; ++c) {
        std::string cls = to_string(static_cast<AgentClass>(c));
        auto it = counts.find(cls);
        int64_t n = it == counts.end() ? 0 : it->second;
        Query(*db, "INSERT INTO agent_count VALUES (?, ?, ?)").bind(split).bind(cls).bind(n).run();
      }
    for (const auto& [name, stat] : sensor_stats) {
      std::string sizes;
      for (auto [w, h] : stat.sizes) sizes += fmt::format("{}{}x{}", sizes.empty() ? "" : " ", w, h);
      Query(*db, "INSERT INTO sensor_stat VALUES (?, ?, ?, ?, ?)")
          .bind(name).bind(stat.kind).bind(stat.frames).bind(sizes).bind(stat.points).run();
    }
    auto put_meta = [&](const char* key, auto value) {
      Query(*db, "INSERT INTO meta VALUES (?, ?)").bind(std::string(key)).bind(value).run();
    };
    put_meta("format", std::string(kFormat));
    put_meta("version", kVersion);
    put_meta("info", info.dump());
  }
};

DatasetWriter::DatasetWriter(const std::string& path) : impl_(std::make_unique<Impl>(path)) {}
DatasetWriter::~DatasetWriter() = default;

void DatasetWriter::put_map(const Map& map) {
  require(!map.name.empty(), "{}: map without a name", impl_->path());
  require(!impl_->maps.count(map.name), "{}: map {} put twice", impl_->path(), map.name);
  std::string blob = encode_map(map);
  impl_->inserting([&] { Query(*impl_->db, "INSERT INTO map VALUES (?, ?)").bind(map.name).bind_blob(blob).run(); });
  impl_->maps.insert(map.name);
}

void DatasetWriter::put_log(const EncodedLog& log) {
  Impl& w = *impl_;
  w.check_new_log(log);
  w.inserting([&] {
    int64_t first_id = w.next_frame_id;
    Query(*w.db, "INSERT INTO log(name, map_name, vehicle_name, split, num_frames, first_frame_id) "
                 "VALUES (?, ?, ?, ?, ?, ?)")
        .bind(log.name).bind(log.map_name).bind(log.vehicle_name).bind(log.split)
        .bind(static_cast<int64_t>(log.frames.size())).bind(first_id).run();
    int64_t log_id = sqlite3_last_insert_rowid(w.db->db());
    for (size_t i = 0; i < log.frames.size(); ++i) {
      const auto& f = log.frames[i];
      Query(*w.db, "INSERT INTO frame VALUES (?, ?, ?, ?, ?, ?)")
          .bind(first_id + static_cast<int64_t>(i)).bind(log_id).bind(static_cast<int64_t>(i))
          .bind(f.token).bind(f.timestamp_us).bind_blob(f.data).run();
    }
    for (const auto& s : log.sensors) {
      Query(*w.db, "INSERT INTO sensor VALUES (?, ?, ?, ?, ?)")
          .bind(first_id + s.frame).bind(s.name).bind(s.kind).bind_blob(s.calibration).bind_blob(s.data).run();
    }
  });
  w.next_frame_id += static_cast<int64_t>(log.frames.size());
  w.logs[log.name] = {log.map_name, static_cast<int>(log.frames.size())};
  for (size_t i = 0; i < log.frames.size(); ++i) w.frame_at[log.frames[i].token] = {log.name, static_cast<int>(i)};
  auto& counts = w.agent_counts[log.split];
  for (const auto& [cls, n] : log.agent_counts) counts[cls] += n;
  for (const auto& s : log.sensors) {
    Impl::SensorStat& stat = w.sensor_stats[s.name];
    stat.kind = s.kind;
    stat.frames += 1;
    stat.points += s.points;
    if (s.kind == kCameraKind) stat.sizes.insert({s.width, s.height});
  }
}

void DatasetWriter::put_scenes(const std::vector<SceneMetadata>& scenes) {
  Impl& w = *impl_;
  std::set<std::string> batch;
  for (const auto& s : scenes) {
    w.check_scene(s);
    require(batch.insert(s.token).second, "{}: scene {} put twice", w.path(), s.token);
  }
  w.inserting([&] {
    for (const auto& s : scenes)
      Query(*w.db, "INSERT INTO scene VALUES (?, ?, ?, ?)").bind(s.token).bind(s.log_name).bind(s.split)
          .bind(static_cast<int64_t>(s.first_frame)).run();
  });
  w.scene_tokens.insert(batch.begin(), batch.end());
}

void DatasetWriter::put_filtered(const std::vector<FilteredScene>& filtered) {
  impl_->inserting([&] {
    for (const auto& f : filtered)
      Query(*impl_->db, "INSERT INTO filtered VALUES (?, ?, ?, ?)").bind(f.token).bind(f.log_name).bind(f.split)
          .bind(f.reason).run();
  });
}

void DatasetWriter::set_info(const nlohmann::json& info) { impl_->info = info; }

void DatasetWriter::commit() {
  Impl& w = *impl_;
  for (const auto& [name, log] : w.logs)
    require(w.maps.count(log.map_name), "{}: log {} uses map '{}', which was never put", w.path(), name, log.map_name);
  w.inserting([&] {
    w.write_summaries();
    w.db->exec(kIndices);
    w.db->exec("COMMIT");
  });
  w.committed = true;
  w.db.reset();  // closes the file before it is renamed
  w.file.commit();
}

// ---- Reader ----

struct Dataset::Impl {
  std::string path;
  mutable std::mutex pool_mutex;
  mutable std::vector<std::unique_ptr<SqliteConnection>> idle;
  mutable std::mutex map_mutex;
  mutable std::map<std::string, std::shared_ptr<const Map>> maps;

  // A pooled connection for the duration of one call.
  class Lease {
   public:
    explicit Lease(const Impl& owner) : owner_(owner) {
      {
        std::lock_guard<std::mutex> lock(owner_.pool_mutex);
        if (!owner_.idle.empty()) {
          c_ = std::move(owner_.idle.back());
          owner_.idle.pop_back();
        }
      }
      if (!c_) c_ = owner_.open();
    }
    ~Lease() {
      std::lock_guard<std::mutex> lock(owner_.pool_mutex);
      owner_.idle.push_back(std::move(c_));
    }
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;
    SqliteConnection& operator*() const { return *c_; }

   private:
    const Impl& owner_;
    std::unique_ptr<SqliteConnection> c_;
  };

  std::unique_ptr<SqliteConnection> open() const {
    return std::make_unique<SqliteConnection>(path, path, SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX, "dataset");
  }

  std::vector<std::string> splits(SqliteConnection& c) const {
    std::vector<std::string> out;
    Query q(c, "SELECT split FROM log UNION SELECT split FROM scene ORDER BY 1");
    while (q.step()) out.push_back(q.text(0));
    return out;
  }

  void require_split(SqliteConnection& c, const std::string& split) const {
    std::vector<std::string> known = splits(c);
    require(std::find(known.begin(), known.end(), split) != known.end(), "{}: no split '{}' (splits: {})", path,
            split, join(known));
  }

  // `count` frames of one log from frame id `first_id` on; idx is checked against `first_index`.
  std::vector<Frame> frames(SqliteConnection& c, const std::string& log_name, int64_t first_id, int first_index,
                            int count) const {
    std::vector<Frame> out;
    Query q(c, "SELECT idx, token, data FROM frame WHERE id BETWEEN ? AND ? ORDER BY id");
    q.bind(first_id).bind(first_id + count - 1);
    while (q.step()) {
      std::string what = fmt::format("{}: log {} frame {}", path, log_name, q.text(1));
      require(q.i64(0) == first_index + static_cast<int64_t>(out.size()), "{}: damaged data (frame index {})", what,
              q.i64(0));
      out.push_back(decode_frame(q.blob(2), what));
    }
    require(static_cast<int>(out.size()) == count, "{}: damaged data (log {}: {} frames where {} were expected)", path,
            log_name, out.size(), count);
    return out;
  }

  // Decodes one sensor row into `frame`.
  void add_sensor(Frame& frame, const std::string& name, const std::string& kind, std::string_view calibration,
                  std::string_view data, bool keep_jpeg = false) const {
    std::string what = fmt::format("{}: frame {} sensor {}", path, frame.token, name);
    if (kind == kCameraKind) {
      CameraImage cam;
      cam.name = name;
      cam.calibration = decode_calibration(calibration, data, what);
      if (keep_jpeg) cam.jpeg = std::string(data);
      else cam.image = decode_image(std::string(data), what);
      frame.sensors.cameras.push_back(std::move(cam));
    } else if (kind == kLidarKind) {
      LidarPointCloud lidar;
      decode_lidar_calibration(calibration, what, lidar);
      decode_lidar_points(data, what, lidar);
      frame.sensors.lidar = std::move(lidar);
    } else {
      fail("{}: damaged data (sensor kind '{}')", what, kind);
    }
  }

  void load_sensor(SqliteConnection& c, int64_t frame_id, Frame& frame, const std::string& name) const {
    Query q(c, "SELECT kind, calibration, data FROM sensor WHERE frame_id = ? AND name = ?");
    q.bind(frame_id).bind(name);
    require(q.step(), "{}: frame {} has no sensor '{}'", path, frame.token, name);
    add_sensor(frame, name, q.text(0), q.blob(1), q.blob(2));
  }

  void load_all_sensors(SqliteConnection& c, int64_t frame_id, Frame& frame, bool keep_jpeg) const {
    Query q(c, "SELECT name, kind, calibration, data FROM sensor WHERE frame_id = ? ORDER BY rowid");
    q.bind(frame_id);
    while (q.step()) add_sensor(frame, q.text(0), q.text(1), q.blob(2), q.blob(3), keep_jpeg);
  }

  std::shared_ptr<const Map> map(SqliteConnection& c, const std::string& name) const {
    std::lock_guard<std::mutex> lock(map_mutex);
    auto it = maps.find(name);
    if (it != maps.end()) return it->second;
    Query q(c, "SELECT data FROM map WHERE name = ?");
    q.bind(name);
    require(q.step(), "{}: no map '{}'", path, name);
    auto map = std::make_shared<Map>();
    std::string what = fmt::format("{}: map {}", path, name);
    decode_map(q.blob(0), what, *map);
    try {
      map->finalize();
    } catch (const Error& e) {
      fail("{}: {}", what, e.what());
    }
    maps.emplace(name, map);
    return map;
  }
};

Dataset::Dataset(const std::string& path) : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  check_file_header(path);
  std::unique_ptr<SqliteConnection> c = impl_->open();
  check_meta(*c);
  impl_->idle.push_back(std::move(c));
}

Dataset::~Dataset() = default;

const std::string& Dataset::path() const { return impl_->path; }

std::vector<std::string> Dataset::splits() const {
  Impl::Lease c(*impl_);
  return impl_->splits(*c);
}

std::vector<std::string> Dataset::scene_tokens(const std::string& split) const {
  Impl::Lease c(*impl_);
  impl_->require_split(*c, split);
  std::vector<std::string> out;
  Query q(*c, "SELECT token FROM scene WHERE split = ? ORDER BY log_name, first_frame");
  q.bind(split);
  while (q.step()) out.push_back(q.text(0));
  return out;
}

std::vector<SceneMetadata> Dataset::scenes(const std::string& split) const {
  Impl::Lease c(*impl_);
  impl_->require_split(*c, split);
  std::vector<SceneMetadata> out;
  Query q(*c,
          "SELECT s.token, s.log_name, l.map_name, s.first_frame FROM scene s JOIN log l ON l.name = s.log_name "
          "WHERE s.split = ? ORDER BY s.log_name, s.first_frame");
  q.bind(split);
  while (q.step()) out.push_back({q.text(0), q.text(1), q.text(2), split, static_cast<int>(q.i64(3))});
  return out;
}

Scene Dataset::scene(const std::string& token, const SensorRequest& sensors) const {
  for (int k : sensors.frames)
    require(k >= 0 && k < Scene::kNumFrames, "{}: scene {}: sensor request for frame {}, outside [0, {}]",
            impl_->path, token, k, Scene::kNumFrames - 1);
  Impl::Lease c(*impl_);
  Scene scene;
  int64_t first_id = 0;
  {
    Query q(*c,
            "SELECT s.log_name, l.map_name, s.split, s.first_frame, l.first_frame_id FROM scene s "
            "JOIN log l ON l.name = s.log_name WHERE s.token = ?");
    q.bind(token);
    require(q.step(), "{}: unknown scene token '{}'", impl_->path, token);
    scene.metadata = {token, q.text(0), q.text(1), q.text(2), static_cast<int>(q.i64(3))};
    first_id = q.i64(4) + scene.metadata.first_frame;
  }
  scene.frames = impl_->frames(*c, scene.metadata.log_name, first_id, scene.metadata.first_frame, Scene::kNumFrames);
  std::set<int> wanted(sensors.frames.begin(), sensors.frames.end());
  for (int k : wanted) {
    for (const std::string& cam : sensors.cameras) impl_->load_sensor(*c, first_id + k, scene.frames[k], cam);
    if (sensors.lidar) impl_->load_sensor(*c, first_id + k, scene.frames[k], kLidarName);
  }
  scene.map = impl_->map(*c, scene.metadata.map_name);
  return scene;
}

std::vector<std::string> Dataset::log_names(const std::string& split) const {
  Impl::Lease c(*impl_);
  impl_->require_split(*c, split);
  std::vector<std::string> out;
  Query q(*c, "SELECT name FROM log WHERE split = ? ORDER BY name");
  q.bind(split);
  while (q.step()) out.push_back(q.text(0));
  return out;
}

Log Dataset::log(const std::string& name, bool with_sensors, bool keep_jpeg) const {
  Impl::Lease c(*impl_);
  Log log;
  log.name = name;
  int64_t first_id = 0, num_frames = 0;
  {
    Query q(*c, "SELECT map_name, vehicle_name, num_frames, first_frame_id FROM log WHERE name = ?");
    q.bind(name);
    require(q.step(), "{}: unknown log '{}'", impl_->path, name);
    log.map_name = q.text(0);
    log.vehicle_name = q.text(1);
    num_frames = q.i64(2);
    first_id = q.i64(3);
  }
  log.frames = impl_->frames(*c, name, first_id, 0, static_cast<int>(num_frames));
  if (with_sensors)
    for (size_t i = 0; i < log.frames.size(); ++i)
      impl_->load_all_sensors(*c, first_id + int64_t(i), log.frames[i], keep_jpeg);
  return log;
}

std::shared_ptr<const Map> Dataset::map(const std::string& name) const {
  Impl::Lease c(*impl_);
  return impl_->map(*c, name);
}

std::vector<FilteredScene> Dataset::filtered() const {
  Impl::Lease c(*impl_);
  std::vector<FilteredScene> out;
  Query q(*c, "SELECT token, log_name, split, reason FROM filtered ORDER BY rowid");
  while (q.step()) out.push_back({q.text(0), q.text(1), q.text(2), q.text(3)});
  return out;
}

nlohmann::json Dataset::info() const {
  Impl::Lease c(*impl_);
  Query q(*c, "SELECT value FROM meta WHERE key = 'info'");
  require(q.step(), "{}: damaged data (no info in meta)", impl_->path);
  return parse_json(q.text(0), impl_->path + ": damaged data: meta 'info'");
}

std::map<std::string, std::map<std::string, int64_t>> Dataset::agent_counts() const {
  Impl::Lease c(*impl_);
  std::map<std::string, std::map<std::string, int64_t>> out;
  Query q(*c, "SELECT split, class, count FROM agent_count");
  while (q.step()) out[q.text(0)][q.text(1)] = q.i64(2);
  return out;
}

std::map<std::string, std::string> Dataset::sensor_summary() const {
  Impl::Lease c(*impl_);
  std::map<std::string, std::string> out;
  Query q(*c, "SELECT name, kind, frames, sizes, points FROM sensor_stat");
  while (q.step()) {
    int64_t frames = q.i64(2);
    if (q.text(1) == kCameraKind)
      out[q.text(0)] = fmt::format("{}, {} frames", q.text(3), frames);
    else
      out[q.text(0)] = fmt::format("{:.0f} points per frame (mean), {} frames",
                                   frames ? double(q.i64(4)) / frames : 0.0, frames);
  }
  return out;
}

}  // namespace sgdrive
