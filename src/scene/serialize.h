// Compact binary blobs for the dataset store: maps, frames (without sensors) and sensor
// calibrations. Every blob is an envelope
//
//   tag (4 ASCII bytes) | version (u16) | payload | CRC-32 of everything before it (u32)
//
// with the payload little-endian and length-prefixed (u32 counts, u32 string lengths). Readers
// check the envelope first and bound-check every read after it, so a damaged blob gives one Error
// naming what it was ("<file>: frame 0123..."), never a crash or silently wrong numbers.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "common/error.h"
#include "scene/frame.h"
#include "geometry/polyline.h"
#include "scene/map.h"

namespace sgdrive {

// Builds one envelope. `what` names the object in errors (a non-finite double is refused: the
// store never holds NaN).
class ByteWriter {
 public:
  ByteWriter(const char (&tag)[5], uint16_t version, std::string what);

  void u8(uint8_t v) { out_.push_back(static_cast<char>(v)); }
  void u32(uint32_t v) { raw(&v, sizeof v); }
  void i32(int32_t v) { raw(&v, sizeof v); }
  void i64(int64_t v) { raw(&v, sizeof v); }
  void f64(double v);
  void str(const std::string& s);
  void count(size_t n);
  void vec2(Vec2 p) { f64(p.x); f64(p.y); }
  void points(const std::vector<Vec2>& points);
  void ids(const std::vector<MapId>& ids);
  template <size_t N>
  void f64s(const std::array<double, N>& values) {
    for (double v : values) f64(v);
  }

  // Uniform names for the *_fields templates in serialize.cpp, which list a struct's fields once
  // for both directions: field() writes here and reads in ByteReader.
  void field(int64_t v) { i64(v); }
  void field(int32_t v) { i32(v); }
  void field(double v) { f64(v); }
  void field(bool v) { u8(v); }
  void field(const std::string& s) { str(s); }
  void field(Vec2 p) { vec2(p); }
  void field(const std::vector<Vec2>& p) { points(p); }
  void field(const Polyline& line) { points(line.points()); }
  void field(const std::vector<MapId>& v) { ids(v); }
  void field(const std::vector<double>& values) {
    count(values.size());
    for (double v : values) f64(v);
  }
  template <size_t N>
  void field(const std::array<double, N>& values) { f64s(values); }
  template <typename E>
  void enumeration(E value, int /*num_values*/, const char* /*name*/) { u8(static_cast<uint8_t>(value)); }
  template <typename T, typename Fields>
  void records(const std::vector<T>& items, Fields fields) {
    count(items.size());
    for (const T& item : items) fields(*this, item);
  }

  std::string finish();  // appends the checksum; the writer is spent afterwards

 private:
  void raw(const void* data, size_t size);
  std::string out_, what_;
};

// Every record (lane, annotation, QA pair, ...) holds at least one 8-byte field or three string
// lengths: the lower bound ByteReader::count() needs.
constexpr size_t kMinRecordBytes = 8;

// Reads one envelope; the constructor checks size, tag, checksum and version.
class ByteReader {
 public:
  ByteReader(std::string_view blob, const char (&tag)[5], uint16_t version, std::string what);

  uint8_t u8();
  uint32_t u32() { return raw<uint32_t>(); }
  int32_t i32() { return raw<int32_t>(); }
  int64_t i64() { return raw<int64_t>(); }
  double f64();
  std::string str();
  // A count of items each at least `min_item_bytes` long: a damaged count cannot make the reader
  // allocate more than the blob could hold.
  size_t count(size_t min_item_bytes);
  Vec2 vec2() { double x = f64(); return {x, f64()}; }
  std::vector<Vec2> points();
  std::vector<MapId> ids();
  template <size_t N>
  void f64s(std::array<double, N>& values) {
    for (double& v : values) v = f64();
  }
  // An enum stored as u8, checked against its number of values.
  template <typename E>
  E enumeration(int num_values, const char* name) {
    uint8_t v = u8();
    if (v >= num_values) damaged(fmt::format("{} value {} out of range", name, v));
    return static_cast<E>(v);
  }

  // The reading side of ByteWriter's field() family.
  void field(int64_t& v) { v = i64(); }
  void field(int32_t& v) { v = i32(); }
  void field(double& v) { v = f64(); }
  void field(bool& v) { v = enumeration<uint8_t>(2, "flag"); }
  void field(std::string& s) { s = str(); }
  void field(Vec2& p) { p = vec2(); }
  void field(std::vector<Vec2>& p) { p = points(); }
  void field(Polyline& line) { line = Polyline(points()); }
  void field(std::vector<MapId>& v) { v = ids(); }
  void field(std::vector<double>& values) {
    values.resize(count(sizeof(double)));
    for (double& v : values) v = f64();
  }
  template <size_t N>
  void field(std::array<double, N>& values) { f64s(values); }
  template <typename E>
  void enumeration(E& value, int num_values, const char* name) { value = enumeration<E>(num_values, name); }
  template <typename T, typename Fields>
  void records(std::vector<T>& items, Fields fields) {
    items.resize(count(kMinRecordBytes));
    for (T& item : items) fields(*this, item);
  }

  void finish() const;  // every payload byte must have been read
  [[noreturn]] void damaged(const std::string& why) const;

 private:
  template <typename T>
  T raw() {
    T v;
    take(&v, sizeof v);
    return v;
  }
  void take(void* data, size_t size);

  std::string_view payload_;
  size_t pos_ = 0;
  std::string what_;
};

uint32_t crc32(std::string_view data);

// Every field of every layer; decode_map fills an empty Map and leaves finalize() to the caller.
std::string encode_map(const Map& map);
void decode_map(std::string_view blob, const std::string& what, Map& map);

// Everything but Frame::sensors.
std::string encode_frame(const Frame& frame, const std::string& what);
Frame decode_frame(std::string_view blob, const std::string& what);

// A camera's calibration with the CRC-32 of its JPEG: the image is stored as its bytes (NAVSIM's
// export copies them), so its checksum travels here, and decoding checks it.
std::string encode_calibration(const CameraCalibration& calibration, std::string_view jpeg, const std::string& what);
CameraCalibration decode_calibration(std::string_view blob, std::string_view jpeg, const std::string& what);

// lidar2ego only; the points travel in their own blob (below).
std::string encode_lidar_calibration(const LidarPointCloud& lidar, const std::string& what);
void decode_lidar_calibration(std::string_view blob, const std::string& what, LidarPointCloud& lidar);

// LiDAR points quantised to 7 bytes each instead of 16: x, y, z as int16 on one per-cloud scale
// (max |coordinate| / 32767: 2.4 mm steps for an 80 m sweep, well below the sensor noise) and the
// intensity as uint8 on its own scale. Data sets with a LiDAR per frame are ~2x smaller this way.
std::string encode_lidar_points(const LidarPointCloud& lidar, const std::string& what);
void decode_lidar_points(std::string_view blob, const std::string& what, LidarPointCloud& lidar);

}  // namespace sgdrive
