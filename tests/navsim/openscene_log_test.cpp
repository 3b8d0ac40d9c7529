// OpenScene log pickles that tests/navsim/fixtures/navsim_download.py writes with Python's pickle
// (protocols 4 and 2) and numpy, read as NAVSIM's scene loader reads them; then broken copies.
#include "navsim/openscene_log.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>

#include "common/error.h"
#include "fixtures.h"

namespace sgdrive {
namespace {

constexpr double X0 = 664000.0, Y0 = 3997000.0;

nlohmann::json expected() {
  std::ifstream in(navsim_download() / "expected.json");
  return nlohmann::json::parse(in);
}

std::string log_path(const std::string& name) {
  return (navsim_download() / "navsim_logs" / "test" / (name + ".pkl")).string();
}

TEST(OpenSceneLog, ReadsEgoStatesAsNavsimDoes) {
  const OpenSceneLog log = read_openscene_log(log_path(expected()["log_a"]));
  EXPECT_EQ(log.log.name, expected()["log_a"]);
  EXPECT_EQ(log.log.map_name, "us-nv-las-vegas-strip");
  EXPECT_EQ(log.log.vehicle_name, "veh-35");
  ASSERT_EQ(log.log.frames.size(), 30u);
  const Frame& f4 = log.log.frames[4];
  EXPECT_EQ(f4.token, "a1b2000000000004");
  EXPECT_EQ(f4.timestamp_us, 1620857000000000 + 4 * 500000);
  EXPECT_EQ(f4.ego.pose.x, X0 + 15);
  EXPECT_EQ(f4.ego.pose.y, Y0 + 2 + 0.01 * 4);
  // Pitch and roll in this frame's quaternion: pyquaternion's yaw is not the z-y'-x'' yaw 0.008.
  EXPECT_NEAR(f4.ego.pose.heading, expected()["frame4_yaw"].get<double>(), 1e-15);
  EXPECT_GT(std::fabs(f4.ego.pose.heading - 0.008), 1e-4);
  EXPECT_NEAR(log.log.frames[3].ego.pose.heading, 0.006, 1e-15);
  EXPECT_DOUBLE_EQ(f4.ego.velocity.x, 5.4);
  EXPECT_EQ(f4.ego.velocity.y, 0.01);
  EXPECT_EQ(f4.ego.acceleration.x, 0.2);
  EXPECT_EQ(f4.ego.acceleration.y, -0.05);
  EXPECT_EQ(f4.command, DrivingCommand::forward);
  EXPECT_EQ(log.log.frames[25].command, DrivingCommand::left);
}

TEST(OpenSceneLog, YawIsPyquaternionsToTheLastBit) {
  // Values from pyquaternion 0.9.9's own Quaternion(w, x, y, z).yaw_pitch_roll[0], run once by hand
  // (docs/experiments.md): a unit quaternion whose z ** 2 (pow) differs from z * z, and one that
  // pyquaternion normalises first.
  EXPECT_EQ(pyquaternion_yaw(0x1.bf0169ece0a1ep-1, -0x1.441adf516551dp-5, -0x1.e21d53ec07740p-7, 0x1.f172076a71368p-2),
            0x1.03855e4a48851p+0);
  EXPECT_EQ(pyquaternion_yaw(0x1.3dd8deb401e6cp+0, 0, 0, -0x1.553e3379c30adp+0), -0x1.a44a7045be5d8p+0);
}

TEST(OpenSceneLog, ReadsBoxesLightsAndRoute) {
  const OpenSceneLog log = read_openscene_log(log_path(expected()["log_a"]));
  const Frame& f2 = log.log.frames[2];
  ASSERT_EQ(f2.annotations.size(), 2u);
  const Annotation& car = f2.annotations[0];
  EXPECT_EQ(car.cls, AgentClass::vehicle);
  EXPECT_DOUBLE_EQ(car.box.x, 11.8);
  EXPECT_EQ(car.box.length, 4.5);
  EXPECT_EQ(car.box.heading, 0.05);
  EXPECT_EQ(car.velocity.x, 4.0);
  EXPECT_EQ(car.velocity.y, 0.1);
  EXPECT_EQ(car.track_token, "track_car");
  EXPECT_EQ(car.instance_token, "inst2_0");
  EXPECT_EQ(f2.annotations[1].cls, AgentClass::pedestrian);
  EXPECT_EQ(f2.annotations[1].box.heading, M_PI);
  ASSERT_EQ(f2.traffic_lights.size(), 2u);
  EXPECT_EQ(f2.traffic_lights[0].lane_connector_id, 10);
  EXPECT_TRUE(f2.traffic_lights[0].is_red());
  EXPECT_FALSE(f2.traffic_lights[1].is_red());
  EXPECT_FALSE(log.log.frames[12].traffic_lights[0].is_red());
  EXPECT_EQ(f2.roadblock_ids, (std::vector<MapId>{100, 200, 101}));
  EXPECT_TRUE(log.log.frames[5].roadblock_ids.empty());
}

TEST(OpenSceneLog, ReadsSensorPathsAndCalibrations) {
  const OpenSceneLog log = read_openscene_log(log_path(expected()["log_a"]));
  ASSERT_EQ(log.sensors.size(), 30u);
  const OpenSceneSensors& s = log.sensors[1];
  EXPECT_EQ(s.lidar_path, expected()["log_a"].get<std::string>() + "/MergedPointCloud/a1b2000000000001.pcd");
  ASSERT_EQ(s.cameras.size(), 8u);
  const OpenSceneSensors::Camera& l0 = s.cameras[1];
  EXPECT_EQ(l0.name, "cam_l0");
  EXPECT_EQ(l0.path, expected()["log_a"].get<std::string>() + "/CAM_L0/a1b2000000000001.jpg");
  // lidar2ego turns by 90 degrees about z and sits at (1.5, 0, 1.8); the camera is 0.1 m along
  // the LiDAR's x axis, which is the car's y axis.
  const auto& t = l0.calibration.sensor2ego_translation;
  EXPECT_NEAR(t[0], 1.5, 1e-15);
  EXPECT_NEAR(t[1], 0.1, 1e-15);
  EXPECT_NEAR(t[2], 1.8, 1e-15);
  const auto& R = l0.calibration.sensor2ego_rotation;
  EXPECT_NEAR(R[1], -1, 1e-15);
  EXPECT_NEAR(R[3], 1, 1e-15);
  EXPECT_NEAR(R[8], 1, 1e-15);
  EXPECT_EQ(l0.calibration.intrinsics[0], 1545.0);
  EXPECT_EQ(l0.calibration.intrinsics[5], 560.0);
  EXPECT_EQ(l0.calibration.distortion.size(), 5u);
}

TEST(OpenSceneLog, ReadsProtocol2AndFramesWithoutAnnotations) {
  const OpenSceneLog log = read_openscene_log(log_path(expected()["log_b"]));
  EXPECT_EQ(log.log.map_name, "us-nv-las-vegas-strip");  // stored as "las_vegas"
  ASSERT_EQ(log.log.frames.size(), 20u);
  EXPECT_TRUE(log.log.frames[3].annotations.empty());
  EXPECT_EQ(log.log.frames[4].annotations.size(), 2u);
}

TEST(OpenSceneLog, BrokenLogsNameTheFileFrameAndField) {
  const std::pair<const char*, const char*> cases[] = {
      {"no_dynamic_state", "frame 2 (token c3d4000000000002): no field 'ego_dynamic_state'"},
      {"unknown_class", "frame 1 (token c3d4000000000001): anns.gt_names"},
      {"box_shape", "anns.gt_boxes"},
      {"map_location", "frame 4 (token c3d4000000000004): map_location"},
      {"command_length", "driving_command: 3 numbers, expected 4"},
      {"nan_pose", "frame 6 (token c3d4000000000006): ego2global_translation: not a finite number"},
      {"time_order", "frame 7 (token c3d4000000000007): timestamp"},
      {"truncated", "truncated"},
  };
  for (const auto& [fault, field] : cases) {
    const std::string path = (navsim_download() / "bad_logs" / (std::string(fault) + ".pkl")).string();
    try {
      read_openscene_log(path);
      ADD_FAILURE() << fault << ": no error";
    } catch (const Error& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find(path), std::string::npos) << message;
      EXPECT_NE(message.find(field), std::string::npos) << fault << ": " << message;
    }
  }
}

}  // namespace
}  // namespace sgdrive
