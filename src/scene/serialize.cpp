#include "scene/serialize.h"

#include <array>
#include <cmath>
#include <cstring>

#include "common/error.h"

namespace sgdrive {

// Blobs are written with memcpy of host-order integers and doubles.
static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "the dataset format is little-endian");

namespace {

constexpr size_t kTagBytes = 4, kVersionBytes = 2, kCrcBytes = 4;

// Blob versions: bump one when its layout changes, and keep reading the old one.
constexpr uint16_t kMapVersion = 1, kFrameVersion = 1, kCalibrationVersion = 1;
// 2: the camera calibration carries the CRC-32 of the camera's JPEG.
constexpr uint16_t kCameraCalibrationVersion = 2;

}  // namespace

uint32_t crc32(std::string_view data) {
  // The reflected IEEE 802.3 polynomial (zlib's crc32), one table lookup per byte.
  static const std::array<uint32_t, 256> table = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  uint32_t c = 0xFFFFFFFFu;
  for (unsigned char b : data) c = table[(c ^ b) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

// ---- ByteWriter ----

ByteWriter::ByteWriter(const char (&tag)[5], uint16_t version, std::string what) : what_(std::move(what)) {
  raw(tag, kTagBytes);
  raw(&version, sizeof version);
}

void ByteWriter::raw(const void* data, size_t size) { out_.append(static_cast<const char*>(data), size); }

void ByteWriter::f64(double v) {
  require(std::isfinite(v), "{}: non-finite number ({}) cannot be stored", what_, v);
  raw(&v, sizeof v);
}

void ByteWriter::count(size_t n) {
  require(n <= UINT32_MAX, "{}: {} items exceed the format's limit", what_, n);
  u32(static_cast<uint32_t>(n));
}

void ByteWriter::str(const std::string& s) {
  count(s.size());
  raw(s.data(), s.size());
}

void ByteWriter::points(const std::vector<Vec2>& points) {
  count(points.size());
  for (Vec2 p : points) vec2(p);
}

void ByteWriter::ids(const std::vector<MapId>& ids) {
  count(ids.size());
  for (MapId id : ids) i64(id);
}

std::string ByteWriter::finish() {
  u32(crc32(out_));
  return std::move(out_);
}

// ---- ByteReader ----

ByteReader::ByteReader(std::string_view blob, const char (&tag)[5], uint16_t version, std::string what)
    : what_(std::move(what)) {
  if (blob.size() < kTagBytes + kVersionBytes + kCrcBytes)
    damaged(fmt::format("{} bytes is too short for a blob", blob.size()));
  if (blob.substr(0, kTagBytes) != std::string_view(tag, kTagBytes))
    damaged(fmt::format("expected a '{}' blob", tag));
  std::string_view body = blob.substr(0, blob.size() - kCrcBytes);
  uint32_t stored;
  std::memcpy(&stored, blob.data() + body.size(), kCrcBytes);
  if (stored != crc32(body)) damaged("checksum mismatch");
  uint16_t found;
  std::memcpy(&found, blob.data() + kTagBytes, kVersionBytes);
  if (found != version) damaged(fmt::format("blob version {}, this build reads version {}", found, version));
  payload_ = body.substr(kTagBytes + kVersionBytes);
}

void ByteReader::damaged(const std::string& why) const { fail("{}: damaged data ({})", what_, why); }

void ByteReader::take(void* data, size_t size) {
  if (payload_.size() - pos_ < size)
    damaged(fmt::format("needs {} bytes at offset {}, {} left", size, pos_, payload_.size() - pos_));
  std::memcpy(data, payload_.data() + pos_, size);
  pos_ += size;
}

uint8_t ByteReader::u8() { return raw<uint8_t>(); }

double ByteReader::f64() {
  double v = raw<double>();
  if (!std::isfinite(v)) damaged("non-finite number");
  return v;
}

size_t ByteReader::count(size_t min_item_bytes) {
  size_t n = u32();
  if (n * min_item_bytes > payload_.size() - pos_)
    damaged(fmt::format("count {} at offset {} exceeds the blob", n, pos_ - sizeof(uint32_t)));
  return n;
}

std::string ByteReader::str() {
  std::string s(count(1), '\0');
  take(s.data(), s.size());
  return s;
}

std::vector<Vec2> ByteReader::points() {
  std::vector<Vec2> out(count(2 * sizeof(double)));
  for (Vec2& p : out) p = vec2();
  return out;
}

std::vector<MapId> ByteReader::ids() {
  std::vector<MapId> out(count(sizeof(MapId)));
  for (MapId& id : out) id = i64();
  return out;
}

void ByteReader::finish() const {
  if (pos_ != payload_.size()) damaged(fmt::format("{} unread bytes at the end", payload_.size() - pos_));
}

// ---- Map ----
//
// Each *_fields template lists a struct's fields once, in blob order; S is ByteWriter (with const
// structs) or ByteReader, so encoding and decoding cannot drift apart.

namespace {

constexpr int kNumBoundaryTypes = 4, kNumTurnTypes = 4, kNumStopLineTypes = 5;
constexpr int kNumCommands = 4, kNumLightStates = 4;

template <typename S, typename L>
void lane_fields(S& s, L& l) {
  s.field(l.id);
  s.field(l.roadblock_id);
  s.field(l.lane_index);
  s.field(l.baseline);
  s.field(l.polygon);
  s.field(l.speed_limit_mps);
  s.field(l.left_neighbor);
  s.field(l.right_neighbor);
  s.field(l.left_boundary);
  s.field(l.right_boundary);
  s.field(l.successors);
  s.field(l.predecessors);
}

template <typename S, typename C>
void lane_connector_fields(S& s, C& c) {
  s.field(c.id);
  s.field(c.roadblock_connector_id);
  s.field(c.exit_lane);
  s.field(c.entry_lane);
  s.field(c.baseline);
  s.field(c.polygon);
  s.field(c.speed_limit_mps);
  s.enumeration(c.turn, kNumTurnTypes, "turn type");
  s.field(c.has_traffic_light);
  s.field(c.stop_line_ids);
}

template <typename S, typename B>
void roadblock_fields(S& s, B& b) {
  s.field(b.id);
  s.field(b.polygon);
  s.field(b.lane_ids);
  s.field(b.successors);
  s.field(b.predecessors);
}

template <typename S, typename C>
void roadblock_connector_fields(S& s, C& c) {
  s.field(c.id);
  s.field(c.polygon);
  s.field(c.lane_connector_ids);
  s.field(c.from_roadblock);
  s.field(c.to_roadblock);
  s.field(c.intersection_id);
}

template <typename S, typename A>
void area_fields(S& s, A& a) {
  s.field(a.id);
  s.field(a.polygon);
}

template <typename S, typename L>
void stop_line_fields(S& s, L& l) {
  s.field(l.id);
  s.enumeration(l.type, kNumStopLineTypes, "stop line type");
  s.field(l.polygon);
}

template <typename S, typename B>
void boundary_fields(S& s, B& b) {
  s.field(b.id);
  s.enumeration(b.type, kNumBoundaryTypes, "boundary type");
  s.field(b.line);
}

template <typename S, typename M>
void map_fields(S& s, M& map) {
  s.field(map.name);
  s.records(map.lanes, [](S& s, auto& item) { lane_fields(s, item); });
  s.records(map.lane_connectors, [](S& s, auto& item) { lane_connector_fields(s, item); });
  s.records(map.roadblocks, [](S& s, auto& item) { roadblock_fields(s, item); });
  s.records(map.roadblock_connectors,
            [](S& s, auto& item) { roadblock_connector_fields(s, item); });
  for (auto* areas : {&map.intersections, &map.crosswalks, &map.walkways, &map.carpark_areas})
    s.records(*areas, [](S& s, auto& item) { area_fields(s, item); });
  s.records(map.stop_lines, [](S& s, auto& item) { stop_line_fields(s, item); });
  s.records(map.boundaries, [](S& s, auto& item) { boundary_fields(s, item); });
}

// ---- Frame ----

template <typename S, typename A>
void annotation_fields(S& s, A& a) {
  s.enumeration(a.cls, kNumAgentClasses, "agent class");
  s.field(a.box.x);
  s.field(a.box.y);
  s.field(a.box.z);
  s.field(a.box.length);
  s.field(a.box.width);
  s.field(a.box.height);
  s.field(a.box.heading);
  s.field(a.velocity);
  s.field(a.track_token);
  s.field(a.instance_token);
}

template <typename S, typename T>
void traffic_light_fields(S& s, T& t) {
  s.field(t.lane_connector_id);
  s.enumeration(t.state, kNumLightStates, "traffic light state");
}

template <typename S, typename Q>
void qa_fields(S& s, Q& q) {
  s.field(q.category);
  s.field(q.question);
  s.field(q.answer);
}

template <typename S, typename F>
void frame_fields(S& s, F& f) {
  s.field(f.token);
  s.field(f.timestamp_us);
  s.field(f.ego.pose.x);
  s.field(f.ego.pose.y);
  s.field(f.ego.pose.heading);
  s.field(f.ego.velocity);
  s.field(f.ego.acceleration);
  s.enumeration(f.command, kNumCommands, "driving command");
  s.records(f.annotations, [](S& s, auto& item) { annotation_fields(s, item); });
  s.records(f.traffic_lights, [](S& s, auto& item) { traffic_light_fields(s, item); });
  s.field(f.roadblock_ids);
  s.records(f.qa, [](S& s, auto& item) { qa_fields(s, item); });
}

}  // namespace

std::string encode_map(const Map& map) {
  ByteWriter w("SGMP", kMapVersion, "map " + map.name);
  map_fields(w, map);
  return w.finish();
}

void decode_map(std::string_view blob, const std::string& what, Map& map) {
  ByteReader r(blob, "SGMP", kMapVersion, what);
  map_fields(r, map);
  r.finish();
}

std::string encode_frame(const Frame& frame, const std::string& what) {
  ByteWriter w("SGFR", kFrameVersion, what);
  frame_fields(w, frame);
  return w.finish();
}

Frame decode_frame(std::string_view blob, const std::string& what) {
  ByteReader r(blob, "SGFR", kFrameVersion, what);
  Frame f;
  frame_fields(r, f);
  r.finish();
  return f;
}

// ---- Calibrations ----

namespace {

template <typename S, typename C>
void calibration_fields(S& s, C& c) {
  s.field(c.width);
  s.field(c.height);
  s.field(c.intrinsics);
  s.field(c.sensor2ego_rotation);
  s.field(c.sensor2ego_translation);
  s.field(c.distortion);
}

}  // namespace

std::string encode_calibration(const CameraCalibration& c, std::string_view jpeg, const std::string& what) {
  ByteWriter w("SGCC", kCameraCalibrationVersion, what);
  calibration_fields(w, c);
  w.u32(crc32(jpeg));
  return w.finish();
}

CameraCalibration decode_calibration(std::string_view blob, std::string_view jpeg, const std::string& what) {
  ByteReader r(blob, "SGCC", kCameraCalibrationVersion, what);
  CameraCalibration c;
  calibration_fields(r, c);
  const uint32_t jpeg_crc = r.u32();
  r.finish();
  require(jpeg_crc == crc32(jpeg), "{}: damaged data (JPEG checksum mismatch)", what);
  return c;
}

std::string encode_lidar_calibration(const LidarPointCloud& lidar, const std::string& what) {
  ByteWriter w("SGLC", kCalibrationVersion, what);
  w.field(lidar.lidar2ego_rotation);
  w.field(lidar.lidar2ego_translation);
  return w.finish();
}

void decode_lidar_calibration(std::string_view blob, const std::string& what, LidarPointCloud& lidar) {
  ByteReader r(blob, "SGLC", kCalibrationVersion, what);
  r.field(lidar.lidar2ego_rotation);
  r.field(lidar.lidar2ego_translation);
  r.finish();
}

namespace {
constexpr uint16_t kLidarPointsVersion = 1;
constexpr size_t kQuantisedPointBytes = 3 * sizeof(int16_t) + 1;
}  // namespace

std::string encode_lidar_points(const LidarPointCloud& lidar, const std::string& what) {
  require(lidar.points.size() % 4 == 0, "{}: {} floats is not N x 4", what, lidar.points.size());
  float max_coordinate = 0, max_intensity = 0;
  for (size_t i = 0; i < lidar.points.size(); ++i) {
    float v = lidar.points[i];
    require(std::isfinite(v), "{}: point {} is not finite", what, i / 4);
    if (i % 4 == 3) max_intensity = std::max(max_intensity, std::abs(v));
    else max_coordinate = std::max(max_coordinate, std::abs(v));
  }
  double scale = max_coordinate > 0 ? max_coordinate / 32767.0 : 1.0;
  double intensity_scale = max_intensity > 0 ? max_intensity / 255.0 : 1.0;
  std::string packed(lidar.size() * kQuantisedPointBytes, '\0');
  char* out = packed.data();
  for (size_t p = 0; p < lidar.size(); ++p) {
    for (int k = 0; k < 3; ++k) {
      int16_t q = static_cast<int16_t>(std::lround(lidar.points[4 * p + k] / scale));
      std::memcpy(out, &q, sizeof q);
      out += sizeof q;
    }
    *out++ = static_cast<char>(std::lround(std::abs(lidar.points[4 * p + 3]) / intensity_scale));
  }
  ByteWriter w("SGLP", kLidarPointsVersion, what);
  w.f64(scale);
  w.f64(intensity_scale);
  w.str(packed);
  return w.finish();
}

void decode_lidar_points(std::string_view blob, const std::string& what, LidarPointCloud& lidar) {
  ByteReader r(blob, "SGLP", kLidarPointsVersion, what);
  double scale = r.f64(), intensity_scale = r.f64();
  std::string packed = r.str();
  r.finish();
  if (packed.size() % kQuantisedPointBytes != 0) r.damaged("point array is not N x 7 bytes");
  size_t n = packed.size() / kQuantisedPointBytes;
  lidar.points.resize(4 * n);
  const char* in = packed.data();
  for (size_t p = 0; p < n; ++p) {
    for (int k = 0; k < 3; ++k) {
      int16_t q;
      std::memcpy(&q, in, sizeof q);
      in += sizeof q;
      lidar.points[4 * p + k] = static_cast<float>(q * scale);
    }
    lidar.points[4 * p + 3] = static_cast<float>(static_cast<uint8_t>(*in++) * intensity_scale);
  }
}

}  // namespace sgdrive
