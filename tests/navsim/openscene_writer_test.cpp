// The OpenScene pickle writer: headings that come back bit for bit through pyquaternion's yaw, and
// pickles that sgdrive's reader (checked against Python elsewhere) reads back.
#include "navsim/openscene_writer.h"

#include <gtest/gtest.h>

#include <cmath>

#include "navsim/openscene_log.h"

namespace sgdrive {
namespace {

TEST(OpenSceneWriter, EveryHeadingComesBackExactly) {
  // A dense sweep of [-pi, pi], and unit by unit around +-1e-6, +-pi/2 and +-pi (subnormal yaws,
  // below 1e-308, are out of reach: sin(yaw / 2) underflows).
  std::vector<double> yaws = {0.0};
  for (int i = 0; i <= 200000; ++i) yaws.push_back(-M_PI + 2 * M_PI * i / 200000);
  for (double centre : {1e-6, -1e-6, M_PI / 2, -M_PI / 2, M_PI, -M_PI}) {
    double up = centre, down = centre;
    for (int k = 0; k < 2000; ++k) {
      up = std::nextafter(up, 4.0), down = std::nextafter(down, -4.0);
      if (up <= M_PI) yaws.push_back(up);
      if (down >= -M_PI) yaws.push_back(down);
    }
  }
  for (double yaw : yaws) {
    const std::array<double, 4> q = quaternion_for_yaw(yaw);
    ASSERT_EQ(pyquaternion_yaw(q[0], q[1], q[2], q[3]), yaw) << yaw;
    // Unit to pyquaternion's tolerance, so that it does not normalise.
    ASSERT_LT(std::fabs(1 - (q[0] * q[0] + q[2] * q[2] + q[3] * q[3])), 1e-14) << yaw;
    ASSERT_LT(std::fabs(q[2]), 3e-8) << yaw;  // pitch: a few hundredths of a microradian at most
  }
}

TEST(OpenSceneWriter, ALogComesBackThroughTheReader) {
  Log log;
  log.name = "log-a";
  log.map_name = "town";
  log.vehicle_name = "car";
  for (int i = 0; i < 3; ++i) {
    Frame f;
    f.token = "000000000000000" + std::to_string(i);
    f.timestamp_us = 1000000 + 500000 * i;
    f.ego.pose = SE2(10.0 + i, -3.25, 0.1 * i - 1.5707963);
    f.ego.velocity = {3.0, 0.125};
    f.ego.acceleration = {-0.5, 0.0};
    f.command = DrivingCommand::right;
    f.roadblock_ids = {7, 9};
    f.traffic_lights = {{12, TrafficLightState::red}, {13, TrafficLightState::yellow}};
    if (i == 1) f.annotations.push_back({AgentClass::bicycle, {1, 2, 0.5, 1.8, 0.6, 1.5, 0.3}, {2.0, -0.5}, "t", "i"});
    f.qa.push_back({"planning", "What next?", "Turn right."});
    log.frames.push_back(f);
  }
  const OpenSceneLog back = parse_openscene_log(openscene_log_pickle(log, {"us-ma-boston", false}), "log-a.pkl");
  EXPECT_EQ(back.log.name, "log-a");
  EXPECT_EQ(back.log.map_name, "us-ma-boston");
  ASSERT_EQ(back.log.frames.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    const Frame &a = log.frames[i], &b = back.log.frames[i];
    EXPECT_EQ(a.token, b.token);
    EXPECT_EQ(a.timestamp_us, b.timestamp_us);
    EXPECT_EQ(a.ego.pose.heading, b.ego.pose.heading);
    EXPECT_EQ(a.ego.velocity.y, b.ego.velocity.y);
    EXPECT_EQ(b.command, DrivingCommand::right);
    EXPECT_EQ(b.roadblock_ids, a.roadblock_ids);
    ASSERT_EQ(b.traffic_lights.size(), 2u);
    EXPECT_TRUE(b.traffic_lights[0].is_red());
    EXPECT_FALSE(b.traffic_lights[1].is_red());  // yellow: NAVSIM knows red or not
    EXPECT_EQ(b.annotations.size(), a.annotations.size());  // frame 0: an empty (0, 7) array
    ASSERT_EQ(b.qa.size(), 1u);
    EXPECT_EQ(b.qa[0].answer, "Turn right.");
  }
  EXPECT_EQ(back.log.frames[1].annotations[0].cls, AgentClass::bicycle);
  EXPECT_EQ(back.log.frames[1].annotations[0].velocity.y, -0.5);
}

}  // namespace
}  // namespace sgdrive
