// build_world_sample on a hand-built scene (which frame feeds which target, what is required)
// and on scenes of a small synthetic world (shapes and invariants).
#include "features/sample.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "common/error.h"
#include "simworld/generate.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;

Annotation vehicle_at(double x, double y, const std::string& token) {
  Annotation a;
  a.box = {x, y, 0.8, 4.5, 1.9, 1.6, 0};
  a.track_token = token;
  return a;
}

LidarPointCloud one_point(float x, float y, float z) {
  LidarPointCloud c;
  c.points = {x, y, z, 1};
  return c;
}

// Driving north 2 m per frame (frame i at (0, 2i), heading π/2). Frames 0–3 carry a 2×2 front
// image of grey level 10·i; frames 3 and 5 a one-point LiDAR cloud and a vehicle ahead.
Scene hand_scene() {
  Scene scene;
  scene.metadata.token = "hand";
  for (int i = 0; i < Scene::kNumFrames; ++i) {
    Frame f;
    f.token = "frame" + std::to_string(i);
    f.ego.pose = SE2(0, 2 * i, M_PI / 2);
    f.ego.velocity = {4, 0};
    f.command = DrivingCommand::left;
    if (i < Scene::kNumHistoryFrames) {
      CameraImage cam;
      cam.name = "cam_f0";
      cam.image = Image(2, 2);
      std::fill(cam.image.pixels.begin(), cam.image.pixels.end(), static_cast<uint8_t>(10 * i));
      f.sensors.cameras.push_back(cam);
    }
    scene.frames.push_back(f);
  }
  Frame& now = scene.frames[3];
  now.annotations = {vehicle_at(12, 1, "now")};
  now.sensors.lidar = one_point(5, 0, 0);  // voxel (10, 50, 8)
  now.qa = {{"planning", "What should the ego do?", "Turn left."}};
  Frame& future = scene.frames[5];
  future.annotations = {vehicle_at(8, -1, "future")};
  future.sensors.lidar = one_point(1, 0, 0);  // own frame: voxel (2, 50, 8); current frame: (1, 4) → (10, 50, 8)
  return scene;
}

TEST(WorldSample, HandBuiltSceneFeedsEachTargetFromItsFrame) {
  FeatureConfig config;
  WorldSample s = build_world_sample(hand_scene(), config);
  EXPECT_EQ(s.token, "hand");
  ASSERT_EQ(s.images.size(), 4u);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(s.images[k].pixels[0], 10 * k);  // oldest first
  EXPECT_EQ(s.ego[0], 1);                                                  // TURN LEFT
  EXPECT_EQ(s.ego[9], 4);                                                  // vx
  ASSERT_EQ(s.conversation.size(), 3u);
  EXPECT_NE(s.conversation[1].content.find("-t-3: (-6.00, 0.0, 0.0)"), std::string::npos);
  EXPECT_NE(s.conversation[1].content.find("[TURN LEFT]"), std::string::npos);
  EXPECT_EQ(s.conversation[2].content,
            "Here is the planning trajectory [PT, (+2.00, 0.0, 0.0), (+4.00, 0.0, 0.0), (+6.00, 0.0, 0.0), "
            "(+8.00, 0.0, 0.0), (+10.00, 0.0, 0.0), (+12.00, 0.0, 0.0), (+14.00, 0.0, 0.0), (+16.00, 0.0, 0.0)].");
  ASSERT_EQ(s.future.poses.size(), 8u);
  EXPECT_NEAR(s.goal.x, 16, 1e-9);
  EXPECT_NEAR(s.goal.y, 0, 1e-9);
  ASSERT_EQ(s.future_normalized.size(), 24u);
  EXPECT_NEAR(s.future_normalized[0], 2 * (2 + 1.57) / 66.74 - 1, 1e-6);
  ASSERT_EQ(s.qa.size(), 1u);
  EXPECT_EQ(s.qa[0].answer, "Turn left.");

  EXPECT_EQ(s.occupancy.occupied(), 1u);
  EXPECT_EQ(s.occupancy.at(10, 50, 8), 1);
  EXPECT_EQ(s.occupancy_future.occupied(), 1u);
  EXPECT_EQ(s.occupancy_future.at(2, 50, 8), 1);  // the released code: the future frame as stored
  ASSERT_EQ(s.agents.size(), 1u);
  EXPECT_EQ(s.agents[0].track_token, "now");
  ASSERT_EQ(s.agents_future.size(), 1u);  // future_idx 1 = frame 3 + 2
  EXPECT_EQ(s.agents_future[0].track_token, "future");

  config.future_cloud_in_current_frame = true;
  EXPECT_EQ(build_world_sample(hand_scene(), config).occupancy_future.at(10, 50, 8), 1);
}

TEST(WorldSample, SwitchesTurnGroupsOff) {
  FeatureConfig config;
  config.queries.dream_world = false;
  config.num_frames = 2;
  WorldSample s = build_world_sample(hand_scene(), config);
  ASSERT_EQ(s.images.size(), 2u);
  EXPECT_EQ(s.images[0].pixels[0], 20);
  EXPECT_TRUE(s.occupancy_future.cells.empty());
  EXPECT_TRUE(s.agents_future.empty());
  EXPECT_EQ(s.conversation[1].content.find("<dream>"), std::string::npos);
  EXPECT_EQ(s.conversation[1].content.rfind("<image><image>\n", 0), 0u);

  config.queries = {0, 0, 0, false};
  Scene no_lidar = hand_scene();
  no_lidar.frames[3].sensors.lidar.reset();
  WorldSample t = build_world_sample(no_lidar, config);  // no occupancy group: no LiDAR needed
  EXPECT_TRUE(t.occupancy.cells.empty());
  EXPECT_TRUE(t.agents.empty());
}

TEST(WorldSample, MissingSensorsAndBadConfigAreErrors) {
  FeatureConfig config;
  config.future_idx = 2;  // frame 7 has no LiDAR
  try {
    build_world_sample(hand_scene(), config);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("scene hand: frame 7 has no LiDAR"), std::string::npos) << e.what();
  }
  Scene no_camera = hand_scene();
  no_camera.frames[1].sensors.cameras.clear();
  EXPECT_THROW(build_world_sample(no_camera, FeatureConfig{}), Error);
  Scene nan_pose = hand_scene();
  nan_pose.frames[6].ego.pose.x = std::nan("");
  try {
    build_world_sample(nan_pose, FeatureConfig{});
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("scene hand: future pose 2 is not finite"), std::string::npos) << e.what();
  }

  FeatureConfig read;
  ConfigReader ok(nlohmann::json::parse(R"({"num_frames": 2, "future_idx": 3,
      "queries": {"occ_tokens": 64, "agent_tokens": 8, "goal_tokens": 1, "dream_world": false},
      "occupancy": {"x_max": 20, "y_min": -10, "y_max": 10, "voxel_size": 1},
      "agents": {"trajectory_filter": true}, "future_cloud_in_current_frame": true})"),
                  "features.json");
  read_config(ok, read);
  EXPECT_EQ(read.num_frames, 2);
  EXPECT_EQ(future_frame_index(read), 9);
  EXPECT_EQ(read.queries.world_tokens(), 73);
  EXPECT_EQ(read.queries.dream_tokens(), 0);
  EXPECT_EQ(read.occupancy.nx(), 20);
  EXPECT_TRUE(read.agents.trajectory_filter);
  for (const char* bad : {R"({"future_idx": 6})", R"({"num_frames": 5})", R"({"queries": {"occ": 4}})",
                          R"({"dream": true})", R"({"agents": {"fov_deg": "wide"}})"}) {
    FeatureConfig c;
    ConfigReader r(nlohmann::json::parse(bad), "features.json");
    EXPECT_THROW(read_config(r, c), Error) << bad;
  }
}

// A small generated world: one train log of 12 s (24 frames, windows every frame), front camera
// and LiDAR on every frame.
class SyntheticWorld : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    fs::path dir = fs::temp_directory_path() / ("sgdrive-features-" + std::to_string(::getpid()));
    fs::create_directories(dir);
    path_ = (dir / "world.sqlite").string();
    WorldPreset preset = parse_world_preset(nlohmann::json::parse(R"({
      "name": "features", "seed": 5,
      "splits": {"train": {"towns": 1, "logs_per_town": 1}},
      "simulation": {"duration_s": 12},
      "sensors": {"cameras": [{"name": "cam_f0", "width": 64, "height": 36}], "lidar": {"azimuth_steps": 180}}
    })"),
                                            "features.json");
    generate_dataset(preset, path_, 2);
  }
  static void TearDownTestSuite() { fs::remove_all(fs::path(path_).parent_path()); }
  static std::string path_;
};
std::string SyntheticWorld::path_;

TEST_F(SyntheticWorld, SamplesHaveTheShapesAndInvariantsOfTheSpec) {
  Dataset data(path_);
  std::vector<std::string> tokens = data.scene_tokens("train");
  ASSERT_GE(tokens.size(), 3u);
  FeatureConfig config;
  size_t agents_seen = 0;
  for (size_t k = 0; k < tokens.size(); k += std::max<size_t>(1, tokens.size() / 4)) {
    WorldSample s = build_world_sample(load_world_sample_scene(data, tokens[k], config), config);
    ASSERT_EQ(s.images.size(), 4u);
    for (const Image& im : s.images) EXPECT_EQ(im.pixels.size(), 64u * 36u * 3u);
    ASSERT_EQ(s.occupancy.cells.size(), 100u * 100u * 16u);
    ASSERT_EQ(s.occupancy_future.cells.size(), 100u * 100u * 16u);
    EXPECT_GT(s.occupancy.occupied(), 0u) << tokens[k];  // at least the road ahead
    EXPECT_GT(s.occupancy_future.occupied(), 0u) << tokens[k];
    for (const auto* agents : {&s.agents, &s.agents_future}) {
      EXPECT_LE(agents->size(), 50u);
      double last = 0;
      for (const AgentTarget& a : *agents) {
        EXPECT_LE(std::abs(std::atan2(a.box[1], a.box[0])), M_PI / 6 + 1e-6);
        EXPECT_LE(std::abs(a.box[0]), 32.0f);
        EXPECT_LE(std::abs(a.box[1]), 32.0f);
        EXPECT_GE(a.label, 0);
        EXPECT_LE(a.label, 2);
        double d = std::hypot(a.box[0], a.box[1]);
        EXPECT_GE(d, last - 1e-5);
        last = d;
      }
      agents_seen += agents->size();
    }
    ParsedTrajectory parsed = parse_trajectory_answer(s.conversation[2].content);
    ASSERT_TRUE(parsed.ok) << parsed.error;
    for (int p = 0; p < 8; ++p) EXPECT_NEAR(parsed.trajectory.poses[p].x, s.future.poses[p].x, 0.0151);
    EXPECT_EQ(s.goal, s.future.poses[7].position());
    EXPECT_EQ(s.history[9], 0);  // the current pose is the origin
  }
  EXPECT_GT(agents_seen, 0u);
}

}  // namespace
}  // namespace sgdrive
