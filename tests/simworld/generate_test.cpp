// The whole generator on a very small world: determinism across thread counts, splits on
// separate towns, and a data set whose scenes are well-formed NAVSIM windows.
#include <gtest/gtest.h>

#include <filesystem>

#include "scene/dataset.h"
#include "simworld/generate.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;

WorldPreset mini_preset() {
  return parse_world_preset(nlohmann::json::parse(R"({
    "name": "mini", "seed": 11,
    "splits": {"train": {"towns": 1, "logs_per_town": 1}, "test": {"towns": 1, "logs_per_town": 2}},
    "simulation": {"duration_s": 10},
    "sensors": {"cameras": [{"name": "cam_f0", "width": 64, "height": 36}]}
  })"),
                            "mini.json");
}

std::string generate(const std::string& name, int threads) {
  fs::path dir = fs::temp_directory_path() / ("sgdrive-generate-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::string path = (dir / name).string();
  generate_dataset(mini_preset(), path, threads);
  return path;
}

void expect_same_frames(const Log& a, const Log& b) {
  ASSERT_EQ(a.frames.size(), b.frames.size());
  for (size_t i = 0; i < a.frames.size(); ++i) {
    const Frame &fa = a.frames[i], &fb = b.frames[i];
    ASSERT_EQ(fa.token, fb.token);
    EXPECT_EQ(fa.timestamp_us, fb.timestamp_us);
    EXPECT_EQ(fa.ego.pose.x, fb.ego.pose.x);
    EXPECT_EQ(fa.ego.pose.heading, fb.ego.pose.heading);
    EXPECT_EQ(fa.ego.velocity.x, fb.ego.velocity.x);
    EXPECT_EQ(fa.command, fb.command);
    EXPECT_EQ(fa.roadblock_ids, fb.roadblock_ids);
    ASSERT_EQ(fa.annotations.size(), fb.annotations.size());
    for (size_t k = 0; k < fa.annotations.size(); ++k) {
      EXPECT_EQ(fa.annotations[k].track_token, fb.annotations[k].track_token);
      EXPECT_EQ(fa.annotations[k].box.x, fb.annotations[k].box.x);
      EXPECT_EQ(fa.annotations[k].box.heading, fb.annotations[k].box.heading);
    }
    ASSERT_EQ(fa.qa.size(), fb.qa.size());
    for (size_t k = 0; k < fa.qa.size(); ++k) EXPECT_EQ(fa.qa[k].answer, fb.qa[k].answer);
    ASSERT_EQ(fa.sensors.cameras.size(), fb.sensors.cameras.size());
    for (size_t k = 0; k < fa.sensors.cameras.size(); ++k)
      EXPECT_EQ(fa.sensors.cameras[k].image.pixels, fb.sensors.cameras[k].image.pixels);
    ASSERT_EQ(fa.sensors.lidar.has_value(), fb.sensors.lidar.has_value());
    if (fa.sensors.lidar) {
      EXPECT_EQ(fa.sensors.lidar->points, fb.sensors.lidar->points);
    }
  }
}

TEST(Generate, SameSeedSameContentWithOneOrTwoThreads) {
  Dataset one(generate("one.sqlite", 1)), two(generate("two.sqlite", 2));
  ASSERT_EQ(one.splits(), two.splits());
  for (const auto& split : one.splits()) {
    ASSERT_EQ(one.scene_tokens(split), two.scene_tokens(split));
    ASSERT_EQ(one.log_names(split), two.log_names(split));
    for (const auto& name : one.log_names(split)) expect_same_frames(one.log(name, true), two.log(name, true));
  }
  EXPECT_EQ(one.filtered().size(), two.filtered().size());
}

TEST(Generate, SplitsUseSeparateTownsAndScenesAreNavsimWindows) {
  Dataset data(generate("layout.sqlite", 2));
  std::set<std::string> train_maps, test_maps;
  for (const auto& name : data.log_names("train")) train_maps.insert(data.log(name).map_name);
  for (const auto& name : data.log_names("test")) test_maps.insert(data.log(name).map_name);
  ASSERT_EQ(train_maps.size(), 1u);
  ASSERT_EQ(test_maps.size(), 1u);
  EXPECT_NE(*train_maps.begin(), *test_maps.begin());
  EXPECT_NE(data.map(*train_maps.begin())->lanes.front().baseline.front().x,
            data.map(*test_maps.begin())->lanes.front().baseline.front().x);

  // 10 s at 2 Hz = 20 frames -> 7 windows per log; every one is kept or filtered with a reason.
  size_t windows = data.scene_tokens("train").size() + data.scene_tokens("test").size() + data.filtered().size();
  EXPECT_EQ(windows, 3u * 7u);
  for (const auto& f : data.filtered()) EXPECT_FALSE(f.reason.empty());

  for (const auto& split : data.splits())
    for (const auto& token : data.scene_tokens(split)) {
      Scene scene = data.scene(token, SensorRequest{{"cam_f0"}, true, {Scene::kCurrentFrame}});
      ASSERT_EQ(int(scene.frames.size()), Scene::kNumFrames);
      EXPECT_EQ(scene.current().token, token);
      EXPECT_FALSE(scene.current().roadblock_ids.empty());
      for (int k = 1; k < Scene::kNumFrames; ++k)
        EXPECT_EQ(scene.frames[k].timestamp_us - scene.frames[k - 1].timestamp_us, 500000);
      const CameraImage* cam = scene.current().sensors.camera("cam_f0");
      ASSERT_NE(cam, nullptr);
      EXPECT_EQ(cam->image.width, 64);
      EXPECT_EQ(cam->image.height, 36);
      ASSERT_TRUE(scene.current().sensors.lidar.has_value());
      EXPECT_GT(scene.current().sensors.lidar->size(), 100u);
      EXPECT_FALSE(scene.current().qa.empty());
      Trajectory future = scene.future_trajectory();
      ASSERT_EQ(future.poses.size(), 8u);
    }
}

}  // namespace
}  // namespace sgdrive
