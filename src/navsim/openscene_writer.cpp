#include "navsim/openscene_writer.h"

#include <cmath>

#include "common/error.h"
#include "navsim/openscene_log.h"
#include "navsim/pickle_writer.h"

namespace sgdrive {

std::array<double, 4> quaternion_for_yaw(double yaw) {
  // Nudges of w and z by a few units in the last place move pyquaternion's yaw by about one unit
  // each, but near +-pi/2, where 1 - 2 (y^2 + z^2) is close to 0 and spaced like z^2, some yaws are
  // out of reach. A pitch component y below 0.03 microradians shifts y^2 + z^2 by a fraction of a
  // unit and reaches them; NAVSIM reads the yaw only, and the squared norm stays within 1e-14 of
  // 1, so pyquaternion does not normalise.
  constexpr int kSteps = 4, kPitchSteps = 256;
  constexpr double kPitchStep = 1e-10;  // y^2 <= 7e-16: far below the 1e-14 that normalises
  const double w0 = std::cos(yaw / 2), z0 = std::sin(yaw / 2);
  auto nudge = [](double v, int steps) {
    for (int k = 0; k < std::abs(steps); ++k) v = std::nextafter(v, steps > 0 ? 2.0 : -2.0);
    return v;
  };
  for (int p = 0; p <= kPitchSteps; ++p) {
    const double y = p * kPitchStep;
    for (int radius = 0; radius <= kSteps; ++radius)  // the smallest nudges first
      for (int dw = -radius; dw <= radius; ++dw)
        for (int dz = -radius; dz <= radius; ++dz) {
          if (std::max(std::abs(dw), std::abs(dz)) != radius) continue;
          const double w = nudge(w0, dw), z = nudge(z0, dz);
          if (pyquaternion_yaw(w, 0, y, z) == yaw) return {w, 0, y, z};
        }
  }
  fail("no quaternion near the rotation by {:.17g} gives that yaw back", yaw);
}

std::string camera_folder(const std::string& name) {
  std::string out = name;
  for (char& c : out) c = char(std::toupper(static_cast<unsigned char>(c)));
  return out;
}

namespace {

std::array<double, 4> quaternion_of(const std::array<double, 9>& R) {  // w, x, y, z
  const double trace = R[0] + R[4] + R[8];
  if (R == std::array<double, 9>{1, 0, 0, 0, 1, 0, 0, 0, 1}) return {1, 0, 0, 0};
  if (trace > 0) {
    const double s = 0.5 / std::sqrt(trace + 1);
    return {0.25 / s, (R[7] - R[5]) * s, (R[2] - R[6]) * s, (R[3] - R[1]) * s};
  }
  if (R[0] > R[4] && R[0] > R[8]) {
    const double s = 2 * std::sqrt(1 + R[0] - R[4] - R[8]);
    return {(R[7] - R[5]) / s, 0.25 * s, (R[1] + R[3]) / s, (R[2] + R[6]) / s};
  }
  if (R[4] > R[8]) {
    const double s = 2 * std::sqrt(1 + R[4] - R[0] - R[8]);
    return {(R[2] - R[6]) / s, (R[1] + R[3]) / s, 0.25 * s, (R[5] + R[7]) / s};
  }
  const double s = 2 * std::sqrt(1 + R[8] - R[0] - R[4]);
  return {(R[3] - R[1]) / s, (R[2] + R[6]) / s, (R[5] + R[7]) / s, 0.25 * s};
}

// 4x4 homogeneous transform of rotation R and translation t.
std::vector<double> homogeneous(const std::array<double, 9>& R, const std::array<double, 3>& t) {
  return {R[0], R[1], R[2], t[0], R[3], R[4], R[5], t[1], R[6], R[7], R[8], t[2], 0, 0, 0, 1};
}

void numbers(pickle::Writer& w, const std::vector<double>& v) { w.array(v, {int64_t(v.size())}); }
template <size_t N>
std::vector<double> vec(const std::array<double, N>& a) {
  return {a.begin(), a.end()};
}

void write_annotations(pickle::Writer& w, const Frame& f) {
  const int64_t n = int64_t(f.annotations.size());
  std::vector<double> boxes, velocities;
  std::vector<std::string> names, tracks, instances;
  for (const Annotation& a : f.annotations) {
    boxes.insert(boxes.end(), {a.box.x, a.box.y, a.box.z, a.box.length, a.box.width, a.box.height, a.box.heading});
    velocities.insert(velocities.end(), {a.velocity.x, a.velocity.y, 0.0});
    names.push_back(to_string(a.cls));
    tracks.push_back(a.track_token);
    instances.push_back(a.instance_token);
  }
  w.begin_dict();
  w.string("gt_boxes"), w.array(boxes, {n, 7});
  w.string("gt_names"), w.array(names);
  w.string("gt_velocity_3d"), w.array(velocities, {n, 3});
  w.string("instance_tokens"), w.array(instances);
  w.string("track_tokens"), w.array(tracks);
  w.end_dict();
}

void write_cameras(pickle::Writer& w, const Log& log, const Frame& f, const std::array<double, 9>& lidar_R,
                   const std::array<double, 3>& lidar_t) {
  // sensor2lidar = lidar2ego^-1 * sensor2ego (R^T for the rotation).
  std::array<double, 9> Rt{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) Rt[size_t(3 * i + j)] = lidar_R[size_t(3 * j + i)];
  w.begin_dict();
  for (const CameraImage& cam : f.sensors.cameras) {
    const CameraCalibration& c = cam.calibration;
    const std::array<double, 9> R = matmul3(Rt, c.sensor2ego_rotation);
    const std::array<double, 3> t = apply3(Rt, {c.sensor2ego_translation[0] - lidar_t[0],
                                                c.sensor2ego_translation[1] - lidar_t[1],
                                                c.sensor2ego_translation[2] - lidar_t[2]});
    w.string(camera_folder(cam.name));
    w.begin_dict();
    w.string("data_path"), w.string(log.name + "/" + camera_folder(cam.name) + "/" + f.token + ".jpg");
    w.string("sensor2lidar_rotation"), w.array(vec(R), {3, 3});
    w.string("sensor2lidar_translation"), numbers(w, vec(t));
    w.string("cam_intrinsic"), w.array(vec(c.intrinsics), {3, 3});
    w.string("distortion"), numbers(w, c.distortion);
    w.string("sgdrive_sensor2ego_rotation"), w.array(vec(c.sensor2ego_rotation), {3, 3});
    w.string("sgdrive_sensor2ego_translation"), numbers(w, vec(c.sensor2ego_translation));
    w.end_dict();
  }
  w.end_dict();
}

void write_frame(pickle::Writer& w, const Log& log, size_t i, const OpenSceneWriteOptions& o) {
  const Frame& f = log.frames[i];
  const SE2& pose = f.ego.pose;
  require(pose.heading >= -M_PI && pose.heading <= M_PI, "log {} frame {}: heading {} outside [-pi, pi]", log.name,
          f.token, pose.heading);
  const std::array<double, 4> q = quaternion_for_yaw(pose.heading);
  const LidarPointCloud* lidar = f.sensors.lidar ? &*f.sensors.lidar : nullptr;
  const std::array<double, 9> lidar_R = lidar ? lidar->lidar2ego_rotation : std::array<double, 9>{1, 0, 0, 0, 1, 0, 0, 0, 1};
  const std::array<double, 3> lidar_t = lidar ? lidar->lidar2ego_translation : std::array<double, 3>{};
  const std::array<double, 9> ego_R = {std::cos(pose.heading), -std::sin(pose.heading), 0, std::sin(pose.heading),
                                       std::cos(pose.heading), 0, 0, 0, 1};
  const std::array<double, 3> ego_t = {pose.x, pose.y, 0};

  w.begin_dict();
  w.string("token"), w.string(f.token);
  w.string("frame_idx"), w.integer(int64_t(i));
  w.string("timestamp"), w.integer(f.timestamp_us);
  w.string("log_name"), w.string(log.name);
  w.string("log_token"), w.string(log.name);
  w.string("scene_name"), w.string(log.name);
  w.string("scene_token"), w.string(log.frames.front().token);
  w.string("map_location"), w.string(o.map_location);
  w.string("roadblock_ids");
  w.begin_list();
  for (MapId id : f.roadblock_ids) w.string(std::to_string(id));
  w.end_list();
  w.string("vehicle_name"), w.string(log.vehicle_name);
  std::vector<double> can_bus(18, 0.0);
  can_bus[0] = pose.x, can_bus[1] = pose.y, can_bus[3] = q[0], can_bus[6] = q[3];
  w.string("can_bus"), numbers(w, can_bus);
  w.string("lidar_path");
  if (o.lidar && lidar) w.string(log.name + "/MergedPointCloud/" + f.token + ".pcd");
  else w.none();
  w.string("lidar2ego_translation"), numbers(w, vec(lidar_t));
  w.string("lidar2ego_rotation"), numbers(w, vec(quaternion_of(lidar_R)));
  w.string("ego2global_translation"), numbers(w, vec(ego_t));
  w.string("ego2global_rotation"), numbers(w, vec(q));
  w.string("ego2global"), w.array(homogeneous(ego_R, ego_t), {4, 4});
  w.string("lidar2ego"), w.array(homogeneous(lidar_R, lidar_t), {4, 4});
  w.string("lidar2global"), w.array(homogeneous(matmul3(ego_R, lidar_R), {0, 0, 0}), {4, 4});
  w.string("ego_dynamic_state");
  w.begin_list();
  for (double v : {f.ego.velocity.x, f.ego.velocity.y, f.ego.acceleration.x, f.ego.acceleration.y}) w.real(v);
  w.end_list();
  w.string("traffic_lights");
  w.begin_list();
  for (const TrafficLightStatus& light : f.traffic_lights) {
    w.begin_tuple();
    w.integer(light.lane_connector_id);
    w.boolean(light.is_red());
    w.end_tuple();
  }
  w.end_list();
  const std::array<float, 4> command = one_hot(f.command);
  w.string("driving_command"), w.array(std::vector<int64_t>(command.begin(), command.end()), {4});
  w.string("cams"), write_cameras(w, log, f, lidar_R, lidar_t);
  w.string("sample_prev");
  if (i > 0) w.string(log.frames[i - 1].token);
  else w.none();
  w.string("sample_next");
  if (i + 1 < log.frames.size()) w.string(log.frames[i + 1].token);
  else w.none();
  w.string("anns"), write_annotations(w, f);
  w.string("occ_gt_final_path"), w.none();
  w.string("flow_gt_final_path"), w.none();
  w.string("sgdrive_qa");
  w.begin_list();
  for (const QAPair& qa : f.qa) {
    w.begin_tuple();
    w.string(qa.category), w.string(qa.question), w.string(qa.answer);
    w.end_tuple();
  }
  w.end_list();
  w.end_dict();
}

}  // namespace

std::string openscene_log_pickle(const Log& log, const OpenSceneWriteOptions& options) {
  pickle::Writer w;
  w.begin_list();
  for (size_t i = 0; i < log.frames.size(); ++i) write_frame(w, log, i, options);
  w.end_list();
  return w.finish();
}

}  // namespace sgdrive
