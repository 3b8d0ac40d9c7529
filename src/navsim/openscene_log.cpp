#include "navsim/openscene_log.h"

#include <cmath>
#include <filesystem>

#include "common/atomic_file.h"
#include "common/error.h"
#include "navsim/nuplan_map.h"
#include "navsim/pickle.h"

namespace sgdrive {

double pyquaternion_yaw(double w, double x, double y, double z) {
  const double norm2 = w * w + x * x + y * y + z * z;  // numpy.dot(q, q)
  if (!(std::fabs(1.0 - norm2) < 1e-14) && norm2 > 0) {
    const double n = std::sqrt(norm2);
    w /= n, x /= n, y /= n, z /= n;
  }
  // pyquaternion squares with `** 2`, which is libm's pow(v, 2.0): now and then one unit in the
  // last place off v * v. The volatile exponent keeps the compiler from turning it into v * v.
  volatile double two = 2.0;
  return std::atan2(2 * (w * z - x * y), 1 - 2 * (std::pow(y, two) + std::pow(z, two)));
}

std::array<double, 9> rotation_matrix(double w, double x, double y, double z) {
  const double n = std::sqrt(w * w + x * x + y * y + z * z);
  w /= n, x /= n, y /= n, z /= n;
  return {1 - 2 * (y * y + z * z), 2 * (x * y - w * z),     2 * (x * z + w * y),
          2 * (x * y + w * z),     1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
          2 * (x * z - w * y),     2 * (y * z + w * x),     1 - 2 * (x * x + y * y)};
}

std::array<double, 9> matmul3(const std::array<double, 9>& a, const std::array<double, 9>& b) {
  std::array<double, 9> c{};
  for (size_t i = 0; i < 3; ++i)
    for (size_t j = 0; j < 3; ++j)
      for (size_t k = 0; k < 3; ++k) c[3 * i + j] += a[3 * i + k] * b[3 * k + j];
  return c;
}

std::array<double, 3> apply3(const std::array<double, 9>& a, const std::array<double, 3>& v) {
  std::array<double, 3> out{};
  for (size_t i = 0; i < 3; ++i)
    for (size_t k = 0; k < 3; ++k) out[i] += a[3 * i + k] * v[k];
  return out;
}

namespace {

using pickle::Value;

// A frame's fields, with errors that say where: "<file>: frame 12 (token 0a1b...): field".
class FrameReader {
 public:
  FrameReader(const Value& frame, const std::string& file, size_t index) : frame_(frame) {
    where_ = fmt::format("{}: frame {}", file, index);
    require(frame.is(Value::Kind::dict), "{}: expected a dict, found {}", where_, pickle::kind_name(frame.kind));
    where_ += fmt::format(" (token {})", text("token"));
  }

  const Value& at(const std::string& key) const {
    const Value* v = frame_.find(key);
    require(v != nullptr, "{}: no field '{}'", where_, key);
    return *v;
  }
  const Value* find(const std::string& key) const { return frame_.find(key); }
  std::string what(const std::string& key) const { return where_ + ": " + key; }

  std::string text(const std::string& key) const { return at(key).as_string(what(key)); }
  int64_t integer(const std::string& key) const { return at(key).as_int(what(key)); }
  // Exactly n finite numbers.
  std::vector<double> numbers(const Value& v, const std::string& key, size_t n) const {
    std::vector<double> out = pickle::numbers(v, what(key));
    require(out.size() == n, "{}: {} numbers, expected {}", what(key), out.size(), n);
    for (double x : out) require(std::isfinite(x), "{}: not a finite number ({})", what(key), x);
    return out;
  }
  std::vector<double> numbers(const std::string& key, size_t n) const { return numbers(at(key), key, n); }

  const std::string& where() const { return where_; }

 private:
  const Value& frame_;
  std::string where_;
};

MapId parse_id(const std::string& text, const std::string& what) {
  char* end = nullptr;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  require(!text.empty() && *end == '\0', "{}: '{}' is not a map id", what, text);
  return v;
}

// NAVSIM maps a bare "las_vegas" to the Las Vegas strip (docs/reference/navsim.md §11.1).
std::string map_location(const std::string& name, const std::string& what) {
  if (name == "las_vegas") return kNuplanLocations[0];
  for (const char* location : kNuplanLocations)
    if (name == location) return name;
  fail("{}: map location '{}' is not one of nuPlan's four", what, name);
}

EgoStatus ego_status(const FrameReader& f) {
  const std::vector<double> t = f.numbers("ego2global_translation", 3);
  const std::vector<double> q = f.numbers("ego2global_rotation", 4);
  const std::vector<double> dynamics = f.numbers("ego_dynamic_state", 4);
  EgoStatus ego;
  ego.pose = SE2(t[0], t[1], pyquaternion_yaw(q[0], q[1], q[2], q[3]));
  ego.velocity = {dynamics[0], dynamics[1]};
  ego.acceleration = {dynamics[2], dynamics[3]};
  return ego;
}

std::vector<Annotation> annotations(const FrameReader& f) {
  const Value* anns = f.find("anns");
  if (!anns || anns->is(Value::Kind::none)) return {};
  require(anns->is(Value::Kind::dict), "{}: expected a dict", f.what("anns"));
  auto field = [&](const char* key) -> const Value& {
    const Value* v = anns->find(key);
    require(v != nullptr, "{}: no field '{}'", f.what("anns"), key);
    return *v;
  };
  std::vector<int64_t> box_shape, velocity_shape;
  const std::vector<double> boxes = pickle::numbers(field("gt_boxes"), f.what("anns.gt_boxes"), &box_shape);
  const std::vector<double> velocities =
      pickle::numbers(field("gt_velocity_3d"), f.what("anns.gt_velocity_3d"), &velocity_shape);
  const std::vector<std::string> names = pickle::strings(field("gt_names"), f.what("anns.gt_names"));
  const std::vector<std::string> tracks = pickle::strings(field("track_tokens"), f.what("anns.track_tokens"));
  const std::vector<std::string> instances = pickle::strings(field("instance_tokens"), f.what("anns.instance_tokens"));
  const size_t n = names.size();
  // An empty gt_boxes may be stored with shape (0,) rather than (0, 7).
  require(boxes.size() == 7 * n && (n == 0 || (box_shape.size() == 2 && box_shape[1] == 7)),
          "{}: shape {} for {} names, expected ({}, 7)", f.what("anns.gt_boxes"), fmt::join(box_shape, "x"), n, n);
  require(velocities.size() == 3 * n, "{}: {} numbers for {} boxes, expected {}", f.what("anns.gt_velocity_3d"),
          velocities.size(), n, 3 * n);
  require(tracks.size() == n && instances.size() == n, "{}: {} track and {} instance tokens for {} boxes",
          f.what("anns"), tracks.size(), instances.size(), n);
  std::vector<Annotation> out(n);
  for (size_t i = 0; i < n; ++i) {
    const double* b = &boxes[7 * i];
    for (int k = 0; k < 7; ++k) require(std::isfinite(b[k]), "{}: box {} is not finite", f.what("anns.gt_boxes"), i);
    // Velocities may be NaN for objects seen once; NAVSIM passes them on, the scorer never reads
    // a static object's velocity, and sgdrive stores no NaN: 0.
    auto finite = [](double v) { return std::isfinite(v) ? v : 0.0; };
    Annotation& a = out[i];
    try {
      a.cls = agent_class_from_string(names[i]);
    } catch (const Error& e) {
      fail("{}: {}", f.what("anns.gt_names"), e.what());
    }
    a.box = {b[0], b[1], b[2], b[3], b[4], b[5], b[6]};
    a.velocity = {finite(velocities[3 * i]), finite(velocities[3 * i + 1])};
    a.track_token = tracks[i];
    a.instance_token = instances[i];
  }
  return out;
}

std::vector<TrafficLightStatus> traffic_lights(const FrameReader& f) {
  std::vector<TrafficLightStatus> out;
  for (const Value& light : f.at("traffic_lights").as_items(f.what("traffic_lights"))) {
    const std::vector<Value>& pair = light.as_items(f.what("traffic_lights"));
    require(pair.size() == 2, "{}: an entry of {} items, expected (lane connector id, is_red)",
            f.what("traffic_lights"), pair.size());
    const MapId id = pair[0].is(Value::Kind::string) ? parse_id(pair[0].text, f.what("traffic_lights"))
                                                     : pair[0].as_int(f.what("traffic_lights"));
    const bool red = pair[1].as_double(f.what("traffic_lights")) != 0;
    out.push_back({id, red ? TrafficLightState::red : TrafficLightState::green});
  }
  return out;
}

// The cameras' calibration: OpenScene stores sensor2lidar; sgdrive stores sensor2ego, which is
// lidar2ego composed with it.
OpenSceneSensors sensors(const FrameReader& f) {
  OpenSceneSensors s;
  if (const Value* path = f.find("lidar_path"); path && path->is(Value::Kind::string)) s.lidar_path = path->text;
  if (f.find("lidar2ego_rotation")) {
    const std::vector<double> q = f.numbers("lidar2ego_rotation", 4);
    s.lidar2ego_rotation = rotation_matrix(q[0], q[1], q[2], q[3]);
    const std::vector<double> t = f.numbers("lidar2ego_translation", 3);
    s.lidar2ego_translation = {t[0], t[1], t[2]};
  }
  const Value* cams = f.find("cams");
  if (!cams || !cams->is(Value::Kind::dict)) return s;
  for (const auto& [key, cam] : *cams->entries) {
    const std::string name = key.as_string(f.what("cams"));
    const std::string what = f.what("cams." + name);
    require(cam.is(Value::Kind::dict), "{}: expected a dict", what);
    auto field = [&](const char* k) -> const Value& {
      const Value* v = cam.find(k);
      require(v != nullptr, "{}: no field '{}'", what, k);
      return *v;
    };
    auto exactly = [&](const char* k, size_t n) {
      std::vector<double> v = pickle::numbers(field(k), what + "." + k);
      require(v.size() == n, "{}.{}: {} numbers, expected {}", what, k, v.size(), n);
      return v;
    };
    OpenSceneSensors::Camera c;
    c.name = name;
    for (char& ch : c.name) ch = char(std::tolower(static_cast<unsigned char>(ch)));
    c.path = field("data_path").as_string(what + ".data_path");
    const std::vector<double> r = exactly("sensor2lidar_rotation", 9), t = exactly("sensor2lidar_translation", 3);
    const std::vector<double> k = exactly("cam_intrinsic", 9);
    std::copy(k.begin(), k.end(), c.calibration.intrinsics.begin());
    std::array<double, 9> sensor2lidar{};
    std::copy(r.begin(), r.end(), sensor2lidar.begin());
    c.calibration.sensor2ego_rotation = matmul3(s.lidar2ego_rotation, sensor2lidar);
    const std::array<double, 3> rotated = apply3(s.lidar2ego_rotation, {t[0], t[1], t[2]});
    for (size_t i = 0; i < 3; ++i) c.calibration.sensor2ego_translation[i] = rotated[i] + s.lidar2ego_translation[i];
    if (const Value* d = cam.find("distortion"); d && !d->is(Value::Kind::none))
      c.calibration.distortion = pickle::numbers(*d, what + ".distortion");
    // sgdrive's exports keep the calibration as stored (export-navsim): prefer it, bit for bit.
    if (cam.find("sgdrive_sensor2ego_rotation")) {
      const std::vector<double> r2 = exactly("sgdrive_sensor2ego_rotation", 9);
      const std::vector<double> t2 = exactly("sgdrive_sensor2ego_translation", 3);
      std::copy(r2.begin(), r2.end(), c.calibration.sensor2ego_rotation.begin());
      std::copy(t2.begin(), t2.end(), c.calibration.sensor2ego_translation.begin());
    }
    s.cameras.push_back(std::move(c));
  }
  return s;
}

}  // namespace

OpenSceneLog parse_openscene_log(const std::string& bytes, const std::string& file) {
  const Value root = pickle::load(bytes, file);
  const std::vector<Value>& frames = root.as_items(file + ": the log");
  require(!frames.empty(), "{}: a log without frames", file);
  OpenSceneLog out;
  out.log.name = std::filesystem::path(file).stem().string();
  for (size_t i = 0; i < frames.size(); ++i) {
    const FrameReader f(frames[i], file, i);
    if (i == 0) {
      out.log.map_name = map_location(f.text("map_location"), f.what("map_location"));
      out.log.vehicle_name = f.find("vehicle_name") ? f.text("vehicle_name") : "";
    } else {
      require(map_location(f.text("map_location"), f.what("map_location")) == out.log.map_name,
              "{}: map location '{}' differs from the log's '{}'", f.what("map_location"), f.text("map_location"),
              out.log.map_name);
    }
    Frame frame;
    frame.token = f.text("token");
    frame.timestamp_us = f.integer("timestamp");
    frame.ego = ego_status(f);
    std::array<float, 4> command{};
    const std::vector<double> one_hot = f.numbers("driving_command", 4);
    for (size_t k = 0; k < 4; ++k) command[k] = float(one_hot[k]);
    frame.command = command_from_one_hot(command);
    frame.annotations = annotations(f);
    frame.traffic_lights = traffic_lights(f);
    for (const std::string& id : pickle::strings(f.at("roadblock_ids"), f.what("roadblock_ids")))
      frame.roadblock_ids.push_back(parse_id(id, f.what("roadblock_ids")));
    if (const Value* qa = f.find("sgdrive_qa"))  // sgdrive's own key (export-navsim)
      for (const Value& pair : qa->as_items(f.what("sgdrive_qa"))) {
        const std::vector<std::string> text = pickle::strings(pair, f.what("sgdrive_qa"));
        require(text.size() == 3, "{}: an entry of {} strings, expected (category, question, answer)",
                f.what("sgdrive_qa"), text.size());
        frame.qa.push_back({text[0], text[1], text[2]});
      }
    if (i > 0)
      require(frame.timestamp_us > out.log.frames.back().timestamp_us, "{}: timestamp {} is not after the previous frame's {}",
              f.what("timestamp"), frame.timestamp_us, out.log.frames.back().timestamp_us);
    out.log.frames.push_back(std::move(frame));
    out.sensors.push_back(sensors(f));
  }
  return out;
}

OpenSceneLog read_openscene_log(const std::string& path) { return parse_openscene_log(read_file(path), path); }

}  // namespace sgdrive
