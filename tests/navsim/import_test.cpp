// import_navsim on the NAVSIM download that tests/navsim/fixtures/navsim_download.py writes: the
// scenes NAVSIM's filter would pick, the frames, maps and sensors, and what is missing.
#include "navsim/import.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

#include "common/error.h"
#include "fixtures.h"
#include "navsim/openscene_log.h"
#include "scene/dataset.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;

NavsimImportOptions options(const std::string& out) {
  NavsimImportOptions o;
  o.logs_dir = (navsim_download() / "navsim_logs" / "test").string();
  o.maps_root = (navsim_download() / "maps").string();
  o.filter_name = (navsim_download() / "scene_filter.yaml").string();
  o.filter = read_scene_filter(o.filter_name);
  o.split = "navtest";
  o.allow_missing_logs = true;
  o.out = (navsim_download() / out).string();
  o.threads = 2;
  return o;
}

TEST(NavsimImport, TakesTheFilteredScenesWithTheirLogsAndMaps) {
  const NavsimImportSummary s = import_navsim(options("filtered.sqlite"));
  EXPECT_EQ(s.logs, 2);
  EXPECT_EQ(s.frames, 50);
  EXPECT_EQ(s.scenes, 3);
  EXPECT_EQ(s.missing_logs, std::vector<std::string>{"2021.01.01.00.00.00_veh-99_missing"});
  EXPECT_TRUE(s.missing_tokens.empty());
  const Dataset data(options("filtered.sqlite").out);
  EXPECT_EQ(data.scene_tokens("navtest"),
            (std::vector<std::string>{"a1b2000000000003", "a1b2000000000009", "c3d4000000000003"}));
  const Scene scene = data.scene("a1b2000000000009");
  EXPECT_EQ(scene.metadata.first_frame, 6);
  EXPECT_EQ(scene.map->name, "us-nv-las-vegas-strip");
  EXPECT_EQ(scene.map->lanes.size(), 4u);
  // The frames are those of the pickle, field for field as the scorer reads them.
  const OpenSceneLog log = read_openscene_log(options("").logs_dir + "/" + scene.metadata.log_name + ".pkl");
  for (int k = 0; k < Scene::kNumFrames; ++k) {
    const Frame& a = scene.frames[size_t(k)];
    const Frame& b = log.log.frames[size_t(6 + k)];
    EXPECT_EQ(a.token, b.token);
    EXPECT_EQ(a.ego.pose.x, b.ego.pose.x);
    EXPECT_EQ(a.ego.pose.heading, b.ego.pose.heading);
    EXPECT_EQ(a.ego.velocity.x, b.ego.velocity.x);
    EXPECT_EQ(a.annotations.size(), b.annotations.size());
    EXPECT_EQ(a.traffic_lights.size(), b.traffic_lights.size());
    EXPECT_EQ(a.roadblock_ids, b.roadblock_ids);
  }
}

TEST(NavsimImport, WindowsAsNavsimsLoaderCutsThem) {
  NavsimImportOptions o = options("windows.sqlite");
  o.filter = NavsimSceneFilter{};  // every window, one per frame, with a route
  o.filter.frame_interval = 1;
  const NavsimImportSummary every = import_navsim(o);
  // Log A: 30 frames -> windows at 0..16; log B: 20 frames -> 0..6; in both, the window at 2 has
  // no route (frame 5's roadblock_ids are empty).
  EXPECT_EQ(every.scenes, 16 + 6);
  EXPECT_EQ(every.filtered.at("no route"), 2);
  o.filter.frame_interval = std::nullopt;  // non-overlapping: A at 0 and 14, B at 0
  EXPECT_EQ(import_navsim(o).scenes, 3);
  o.filter.frame_interval = 1;
  o.filter.max_scenes = 5;
  EXPECT_EQ(import_navsim(o).scenes, 5);
}

TEST(NavsimImport, CopiesRequestedSensorsAndReportsMissingOnes) {
  NavsimImportOptions o = options("sensors.sqlite");
  o.sensors_dir = (navsim_download() / "sensor_blobs" / "test").string();
  o.cameras = {"cam_f0", "cam_l0"};
  o.lidar = true;
  const NavsimImportSummary s = import_navsim(o);
  EXPECT_EQ(s.scenes_missing_sensors, std::vector<std::string>{"c3d4000000000003"});  // B's first frames are missing
  EXPECT_FALSE(s.missing_sensor_files.empty());
  const Dataset data(o.out);
  EXPECT_EQ(data.info()["scenes_missing_sensors"], nlohmann::json::array({"c3d4000000000003"}));
  SensorRequest request{{"cam_f0", "cam_l0"}, true, {0, 1, 2, 3}};
  const Scene scene = data.scene("a1b2000000000009", request);
  const CameraImage* l0 = scene.frames[0].sensors.camera("cam_l0");
  ASSERT_NE(l0, nullptr);
  EXPECT_EQ(l0->image.width, 16);
  EXPECT_EQ(l0->image.height, 8);
  EXPECT_EQ(l0->calibration.width, 16);
  EXPECT_NEAR(l0->calibration.sensor2ego_translation[1], 0.1, 1e-15);
  ASSERT_TRUE(scene.frames[1].sensors.lidar);
  const LidarPointCloud& lidar = *scene.frames[1].sensors.lidar;  // log frame 7
  ASSERT_EQ(lidar.size(), 2u);
  EXPECT_NEAR(lidar.points[0], 8.0, 0.01);  // x = 1 + frame index, quantised in the store
  EXPECT_NEAR(lidar.points[3], 7.0, 0.1);   // intensity
  EXPECT_NEAR(lidar.lidar2ego_translation[0], 1.5, 1e-15);
  EXPECT_THROW(data.scene("c3d4000000000003", request), Error);
  EXPECT_NO_THROW(data.scene("c3d4000000000003"));
}

TEST(NavsimImport, MissingLogsAreAnErrorUnlessAllowedAndNothingIsWritten) {
  NavsimImportOptions o = options("missing.sqlite");
  o.allow_missing_logs = false;
  try {
    import_navsim(o);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("scene_filter.yaml: log_names: 1 of the 3 logs"), std::string::npos) << message;
  }
  EXPECT_FALSE(fs::exists(o.out));
  o = options("badmap.sqlite");
  o.maps_root = (navsim_download() / "no-maps").string();
  EXPECT_THROW(import_navsim(o), Error);
  EXPECT_FALSE(fs::exists(o.out));
  o = options("short.sqlite");
  o.filter.num_future_frames = 8;
  EXPECT_THROW(import_navsim(o), Error);
}

}  // namespace
}  // namespace sgdrive
