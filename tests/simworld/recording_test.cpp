// The log recorder, the trivial-scene filter and the QA generator, on hand-built inputs.
#include <gtest/gtest.h>

#include "scene/scene.h"
#include "simworld/filter.h"
#include "simworld/generate.h"
#include "simworld/qa.h"

namespace sgdrive {
namespace {

TEST(RecordFrame, ExpressesAgentsInTheEgoFrame) {
  WorldSnapshot snapshot;
  snapshot.timestamp_us = 1500000;
  snapshot.ego.pose = SE2(100, 50, M_PI / 2);  // facing +y
  Actor ahead{"aaaa", AgentClass::vehicle, OrientedBox{SE2(100, 60, M_PI / 2), 4.5, 1.9}, 1.6, Vec2(0, 5)};
  Actor left{"bbbb", AgentClass::pedestrian, OrientedBox{SE2(97, 50, 0), 0.6, 0.6}, 1.7, Vec2(1, 0)};
  Actor far{"cccc", AgentClass::vehicle, OrientedBox{SE2(100, 200, 0), 4.5, 1.9}, 1.6, Vec2()};
  snapshot.actors = {ahead, left, far};
  Frame frame = record_frame(snapshot, "0123456789abcdef", 80);
  EXPECT_EQ(frame.token, "0123456789abcdef");
  EXPECT_EQ(frame.timestamp_us, 1500000);
  ASSERT_EQ(frame.annotations.size(), 2u);  // the one 150 m away is beyond the annotation range
  const Annotation& a = frame.annotations[0];
  EXPECT_NEAR(a.box.x, 10, 1e-9);           // 10 m ahead
  EXPECT_NEAR(a.box.y, 0, 1e-9);
  EXPECT_NEAR(a.box.z, 0.8, 1e-9);          // centre of a 1.6 m box standing on the road
  EXPECT_NEAR(a.box.heading, 0, 1e-9);
  EXPECT_NEAR(a.velocity.x, 5, 1e-9);       // moving away, along the ego's x axis
  EXPECT_NEAR(a.velocity.y, 0, 1e-9);
  EXPECT_DOUBLE_EQ(a.box.length, 4.5);
  const Annotation& p = frame.annotations[1];
  EXPECT_EQ(p.cls, AgentClass::pedestrian);
  EXPECT_NEAR(p.box.x, 0, 1e-9);            // world (97, 50) is 3 m to the ego's left
  EXPECT_NEAR(p.box.y, 3, 1e-9);
  EXPECT_NEAR(p.box.heading, -M_PI / 2, 1e-9);
  EXPECT_NEAR(p.velocity.x, 0, 1e-9);       // world +x is the ego's right (-y)
  EXPECT_NEAR(p.velocity.y, -1, 1e-9);
}

TEST(Token, SixteenHexCharactersDeterministic) {
  std::string t = make_token(42);
  EXPECT_EQ(t.size(), 16u);
  EXPECT_EQ(t.find_first_not_of("0123456789abcdef"), std::string::npos);
  EXPECT_EQ(t, make_token(42));
  EXPECT_NE(t, make_token(43));
}

// A log whose ego drives along +x with speed v(t) (2 Hz frames).
Log straight_log(const std::function<double(double)>& position, DrivingCommand command) {
  Log log;
  log.name = "log";
  for (int i = 0; i < Scene::kNumFrames; ++i) {
    double t = 0.5 * i;
    Frame f;
    f.token = make_token(i);
    f.timestamp_us = int64_t(t * 1e6);
    f.ego.pose = SE2(position(t), 0, 0);
    f.ego.velocity = Vec2((position(t + 1e-3) - position(t - 1e-3)) / 2e-3, 0);
    f.command = command;
    f.roadblock_ids = {1};
    log.frames.push_back(f);
  }
  return log;
}

TEST(SceneFilter, FlagsStationaryAndConstantVelocityScenes) {
  SceneFilterConfig config;
  auto still = straight_log([](double) { return 0.0; }, DrivingCommand::forward);
  EXPECT_EQ(trivial_scene_reason(still, 0, config), "stationary");
  auto cruise = straight_log([](double t) { return 10 * t; }, DrivingCommand::forward);
  EXPECT_EQ(trivial_scene_reason(cruise, 0, config), "constant_velocity");
  // Same motion under a turn command is kept: the command makes it a decision.
  EXPECT_EQ(trivial_scene_reason(straight_log([](double t) { return 10 * t; }, DrivingCommand::left), 0, config), "");
  // Braking from 10 m/s at 2 m/s^2 from t = 1.5 s: at 4 s into the future (t = 5.5 s) the ego
  // stands 25 m from where it was, constant velocity predicts 40 m.
  auto braking = straight_log(
      [](double t) {
        double tb = std::clamp(t - 1.5, 0.0, 5.0);
        return 10 * std::min(t, 1.5) + 10 * tb - tb * tb;
      },
      DrivingCommand::forward);
  EXPECT_EQ(trivial_scene_reason(braking, 0, config), "");
  config.enabled = false;
  EXPECT_EQ(trivial_scene_reason(still, 0, config), "");
}

TEST(QA, AnswersFromTheGroundTruth) {
  Log log = straight_log([](double t) { return 8 * t; }, DrivingCommand::forward);
  // A vehicle 12 m ahead in the ego lane that stops 1.5 s after the current frame.
  for (int i = 0; i < Scene::kNumFrames; ++i) {
    Annotation a;
    a.cls = AgentClass::vehicle;
    a.box = {12, 0.3, 0.8, 4.5, 1.9, 1.6, 0};
    a.velocity = Vec2(i < Scene::kCurrentFrame + 3 ? 4 : 0, 0);
    a.track_token = "lead";
    log.frames[i].annotations.push_back(a);
    Annotation behind = a;
    behind.box.x = -10;
    behind.track_token = "behind";
    log.frames[i].annotations.push_back(behind);
  }
  Map empty;
  empty.finalize();
  auto qa = make_qa(log, Scene::kCurrentFrame, empty);
  auto find = [&](const std::string& category, const std::string& word) {
    for (const auto& item : qa)
      if (item.category == category && item.question.find(word) != std::string::npos) return item.answer;
    return std::string("<missing>");
  };
  EXPECT_EQ(find("perception", "objects"), "A vehicle 12 m ahead, straight ahead.");
  EXPECT_EQ(find("prediction", "stop"), "Yes, the vehicle 12 m ahead comes to a stop in about 1.5 s.");
  EXPECT_EQ(find("perception", "traffic light"), "There is no traffic light ahead on the current lane.");
  EXPECT_EQ(find("planning", "do next"), "Keep a steady speed, following the lane.");
}

}  // namespace
}  // namespace sgdrive
