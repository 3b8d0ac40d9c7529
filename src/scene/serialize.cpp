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

// Every record (lane, annotation, QA pair, ...) holds at least one 8-byte field or three string
// lengths: the lower bound ByteReader::count() needs.
constexpr size_t kMinRecordBytes = 8;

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

namespace {

constexpr int kNumBoundaryTypes = 4, kNumTurnTypes = 4, kNumStopLineTypes = 5;

void write_areas(ByteWriter& w, const std::vector<MapArea>& areas) {
  w.count(areas.size());
  for (const MapArea& a : areas) {
    w.i64(a.id);
    w.points(a.polygon);
  }
}

std::vector<MapArea> read_areas(ByteReader& r) {
  std::vector<MapArea> out(r.count(kMinRecordBytes));
  for (MapArea& a : out) {
    a.id = r.i64();
    a.polygon = r.points();
  }
  return out;
}

}  // namespace

std::string encode_map(const Map& map) {
  ByteWriter w("SGMP", kMapVersion, "map " + map.name);
  w.str(map.name);
  w.count(map.lanes.size());
  for (const Lane& l : map.lanes) {
    w.i64(l.id);
    w.i64(l.roadblock_id);
    w.i32(l.lane_index);
    w.points(l.baseline.points());
    w.points(l.polygon);
    w.f64(l.speed_limit_mps);
    w.i64(l.left_neighbor);
    w.i64(l.right_neighbor);
    w.i64(l.left_boundary);
    w.i64(l.right_boundary);
    w.ids(l.successors);
    w.ids(l.predecessors);
  }
  w.count(map.lane_connectors.size());
  for (const LaneConnector& c : map.lane_connectors) {
    w.i64(c.id);
    w.i64(c.roadblock_connector_id);
    w.i64(c.exit_lane);
    w.i64(c.entry_lane);
    w.points(c.baseline.points());
    w.points(c.polygon);
    w.f64(c.speed_limit_mps);
    w.u8(static_cast<uint8_t>(c.turn));
    w.u8(c.has_traffic_light);
    w.ids(c.stop_line_ids);
  }
  w.count(map.roadblocks.size());
  for (const Roadblock& b : map.roadblocks) {
    w.i64(b.id);
    w.points(b.polygon);
    w.ids(b.lane_ids);
    w.ids(b.successors);
    w.ids(b.predecessors);
  }
  w.count(map.roadblock_connectors.size());
  for (const RoadblockConnector& c : map.roadblock_connectors) {
    w.i64(c.id);
    w.points(c.polygon);
    w.ids(c.lane_connector_ids);
    w.i64(c.from_roadblock);
    w.i64(c.to_roadblock);
    w.i64(c.intersection_id);
  }
  write_areas(w, map.intersections);
  write_areas(w, map.crosswalks);
  write_areas(w, map.walkways);
  write_areas(w, map.carpark_areas);
  w.count(map.stop_lines.size());
  for (const StopLine& s : map.stop_lines) {
    w.i64(s.id);
    w.u8(static_cast<uint8_t>(s.type));
    w.points(s.polygon);
  }
  w.count(map.boundaries.size());
  for (const Boundary& b : map.boundaries) {
    w.i64(b.id);
    w.u8(static_cast<uint8_t>(b.type));
    w.points(b.line.points());
  }
  return w.finish();
}

void decode_map(std::string_view blob, const std::string& what, Map& map) {
  ByteReader r(blob, "SGMP", kMapVersion, what);
  map.name = r.str();
  map.lanes.resize(r.count(kMinRecordBytes));
  for (Lane& l : map.lanes) {
    l.id = r.i64();
    l.roadblock_id = r.i64();
    l.lane_index = r.i32();
    l.baseline = Polyline(r.points());
    l.polygon = r.points();
    l.speed_limit_mps = r.f64();
    l.left_neighbor = r.i64();
    l.right_neighbor = r.i64();
    l.left_boundary = r.i64();
    l.right_boundary = r.i64();
    l.successors = r.ids();
    l.predecessors = r.ids();
  }
  map.lane_connectors.resize(r.count(kMinRecordBytes));
  for (LaneConnector& c : map.lane_connectors) {
    c.id = r.i64();
    c.roadblock_connector_id = r.i64();
    c.exit_lane = r.i64();
    c.entry_lane = r.i64();
    c.baseline = Polyline(r.points());
    c.polygon = r.points();
    c.speed_limit_mps = r.f64();
    c.turn = r.enumeration<TurnType>(kNumTurnTypes, "turn type");
    c.has_traffic_light = r.enumeration<uint8_t>(2, "traffic light flag");
    c.stop_line_ids = r.ids();
  }
  map.roadblocks.resize(r.count(kMinRecordBytes));
  for (Roadblock& b : map.roadblocks) {
    b.id = r.i64();
    b.polygon = r.points();
    b.lane_ids = r.ids();
    b.successors = r.ids();
    b.predecessors = r.ids();
  }
  map.roadblock_connectors.resize(r.count(kMinRecordBytes));
  for (RoadblockConnector& c : map.roadblock_connectors) {
    c.id = r.i64();
    c.polygon = r.points();
    c.lane_connector_ids = r.ids();
    c.from_roadblock = r.i64();
    c.to_roadblock = r.i64();
    c.intersection_id = r.i64();
  }
  map.intersections = read_areas(r);
  map.crosswalks = read_areas(r);
  map.walkways = read_areas(r);
  map.carpark_areas = read_areas(r);
  map.stop_lines.resize(r.count(kMinRecordBytes));
  for (StopLine& s : map.stop_lines) {
    s.id = r.i64();
    s.type = r.enumeration<StopLineType>(kNumStopLineTypes, "stop line type");
    s.polygon = r.points();
  }
  map.boundaries.resize(r.count(kMinRecordBytes));
  for (Boundary& b : map.boundaries) {
    b.id = r.i64();
    b.type = r.enumeration<BoundaryType>(kNumBoundaryTypes, "boundary type");
    b.line = Polyline(r.points());
  }
  r.finish();
}

// ---- Frame ----

std::string encode_frame(const Frame& frame, const std::string& what) {
  ByteWriter w("SGFR", kFrameVersion, what);
  w.str(frame.token);
  w.i64(frame.timestamp_us);
  w.f64(frame.ego.pose.x);
  w.f64(frame.ego.pose.y);
  w.f64(frame.ego.pose.heading);
  w.vec2(frame.ego.velocity);
  w.vec2(frame.ego.acceleration);
  w.u8(static_cast<uint8_t>(frame.command));
  w.count(frame.annotations.size());
  for (const Annotation& a : frame.annotations) {
    w.u8(static_cast<uint8_t>(a.cls));
    const Box3& b = a.box;
    for (double v : {b.x, b.y, b.z, b.length, b.width, b.height, b.heading}) w.f64(v);
    w.vec2(a.velocity);
    w.str(a.track_token);
    w.str(a.instance_token);
  }
  w.count(frame.traffic_lights.size());
  for (const TrafficLightStatus& t : frame.traffic_lights) {
    w.i64(t.lane_connector_id);
    w.u8(static_cast<uint8_t>(t.state));
  }
  w.ids(frame.roadblock_ids);
  w.count(frame.qa.size());
  for (const QAPair& q : frame.qa) {
    w.str(q.category);
    w.str(q.question);
    w.str(q.answer);
  }
  return w.finish();
}

Frame decode_frame(std::string_view blob, const std::string& what) {
  constexpr int kNumCommands = 4, kNumLightStates = 4;
  ByteReader r(blob, "SGFR", kFrameVersion, what);
  Frame f;
  f.token = r.str();
  f.timestamp_us = r.i64();
  f.ego.pose.x = r.f64();
  f.ego.pose.y = r.f64();
  f.ego.pose.heading = r.f64();
  f.ego.velocity = r.vec2();
  f.ego.acceleration = r.vec2();
  f.command = r.enumeration<DrivingCommand>(kNumCommands, "driving command");
  f.annotations.resize(r.count(kMinRecordBytes));
  for (Annotation& a : f.annotations) {
    a.cls = r.enumeration<AgentClass>(kNumAgentClasses, "agent class");
    Box3& b = a.box;
    for (double* v : {&b.x, &b.y, &b.z, &b.length, &b.width, &b.height, &b.heading}) *v = r.f64();
    a.velocity = r.vec2();
    a.track_token = r.str();
    a.instance_token = r.str();
  }
  f.traffic_lights.resize(r.count(kMinRecordBytes));
  for (TrafficLightStatus& t : f.traffic_lights) {
    t.lane_connector_id = r.i64();
    t.state = r.enumeration<TrafficLightState>(kNumLightStates, "traffic light state");
  }
  f.roadblock_ids = r.ids();
  f.qa.resize(r.count(kMinRecordBytes));
  for (QAPair& q : f.qa) {
    q.category = r.str();
    q.question = r.str();
    q.answer = r.str();
  }
  r.finish();
  return f;
}

// ---- Calibrations ----

std::string encode_calibration(const CameraCalibration& c, const std::string& what) {
  ByteWriter w("SGCC", kCalibrationVersion, what);
  w.i32(c.width);
  w.i32(c.height);
  w.f64s(c.intrinsics);
  w.f64s(c.sensor2ego_rotation);
  w.f64s(c.sensor2ego_translation);
  w.count(c.distortion.size());
  for (double d : c.distortion) w.f64(d);
  return w.finish();
}

CameraCalibration decode_calibration(std::string_view blob, const std::string& what) {
  ByteReader r(blob, "SGCC", kCalibrationVersion, what);
  CameraCalibration c;
  c.width = r.i32();
  c.height = r.i32();
  r.f64s(c.intrinsics);
  r.f64s(c.sensor2ego_rotation);
  r.f64s(c.sensor2ego_translation);
  c.distortion.resize(r.count(sizeof(double)));
  for (double& d : c.distortion) d = r.f64();
  r.finish();
  return c;
}

std::string encode_lidar_calibration(const LidarPointCloud& lidar, const std::string& what) {
  ByteWriter w("SGLC", kCalibrationVersion, what);
  w.f64s(lidar.lidar2ego_rotation);
  w.f64s(lidar.lidar2ego_translation);
  return w.finish();
}

void decode_lidar_calibration(std::string_view blob, const std::string& what, LidarPointCloud& lidar) {
  ByteReader r(blob, "SGLC", kCalibrationVersion, what);
  r.f64s(lidar.lidar2ego_rotation);
  r.f64s(lidar.lidar2ego_translation);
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
