// export-navsim then import-navsim gives back the data set: every map field, every frame field
// (as the store encodes them), the scenes, the camera JPEGs byte for byte and the LiDAR points.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>

#include "navsim/export.h"
#include "navsim/import.h"
#include "scene/dataset.h"
#include "scene/serialize.h"
#include "simworld/generate.h"
#include "simworld/preset.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;

template <typename T>
void expect_same_rings(const std::vector<T>& a, const std::vector<T>& b, const char* layer) {
  ASSERT_EQ(a.size(), b.size()) << layer;
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].id, b[i].id) << layer;
    EXPECT_EQ(a[i].polygon, b[i].polygon) << layer << " " << a[i].id;
  }
}

// Field by field first, so that a difference says where; then the whole encoding.
void expect_same_map(const Map& a, const Map& b) {
  EXPECT_EQ(a.name, b.name);
  expect_same_rings(a.lanes, b.lanes, "lane");
  for (size_t i = 0; i < std::min(a.lanes.size(), b.lanes.size()); ++i) {
    const Lane &x = a.lanes[i], &y = b.lanes[i];
    EXPECT_EQ(x.roadblock_id, y.roadblock_id) << "lane " << x.id;
    EXPECT_EQ(x.lane_index, y.lane_index) << "lane " << x.id;
    EXPECT_EQ(x.baseline.points(), y.baseline.points()) << "lane " << x.id;
    EXPECT_EQ(x.speed_limit_mps, y.speed_limit_mps) << "lane " << x.id;
    EXPECT_EQ(x.left_neighbor, y.left_neighbor) << "lane " << x.id;
    EXPECT_EQ(x.right_neighbor, y.right_neighbor) << "lane " << x.id;
    EXPECT_EQ(x.left_boundary, y.left_boundary) << "lane " << x.id;
    EXPECT_EQ(x.right_boundary, y.right_boundary) << "lane " << x.id;
    EXPECT_EQ(x.successors, y.successors) << "lane " << x.id;
    EXPECT_EQ(x.predecessors, y.predecessors) << "lane " << x.id;
  }
  expect_same_rings(a.lane_connectors, b.lane_connectors, "lane connector");
  for (size_t i = 0; i < std::min(a.lane_connectors.size(), b.lane_connectors.size()); ++i) {
    const LaneConnector &x = a.lane_connectors[i], &y = b.lane_connectors[i];
    EXPECT_EQ(x.baseline.points(), y.baseline.points()) << "connector " << x.id;
    EXPECT_EQ(x.turn, y.turn) << "connector " << x.id;
    EXPECT_EQ(x.has_traffic_light, y.has_traffic_light) << "connector " << x.id;
    EXPECT_EQ(x.stop_line_ids, y.stop_line_ids) << "connector " << x.id;
    EXPECT_EQ(x.speed_limit_mps, y.speed_limit_mps) << "connector " << x.id;
    EXPECT_EQ(x.roadblock_connector_id, y.roadblock_connector_id) << "connector " << x.id;
  }
  expect_same_rings(a.roadblocks, b.roadblocks, "roadblock");
  expect_same_rings(a.roadblock_connectors, b.roadblock_connectors, "roadblock connector");
  for (size_t i = 0; i < std::min(a.roadblock_connectors.size(), b.roadblock_connectors.size()); ++i)
    EXPECT_EQ(a.roadblock_connectors[i].intersection_id, b.roadblock_connectors[i].intersection_id);
  expect_same_rings(a.intersections, b.intersections, "intersection");
  expect_same_rings(a.crosswalks, b.crosswalks, "crosswalk");
  expect_same_rings(a.walkways, b.walkways, "walkway");
  expect_same_rings(a.carpark_areas, b.carpark_areas, "carpark");
  expect_same_rings(a.stop_lines, b.stop_lines, "stop line");
  ASSERT_EQ(a.boundaries.size(), b.boundaries.size());
  for (size_t i = 0; i < a.boundaries.size(); ++i) {
    EXPECT_EQ(a.boundaries[i].type, b.boundaries[i].type) << "boundary " << a.boundaries[i].id;
    EXPECT_EQ(a.boundaries[i].line.points(), b.boundaries[i].line.points()) << "boundary " << a.boundaries[i].id;
  }
  EXPECT_TRUE(encode_map(a) == encode_map(b));
}

class RoundTrip : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("sgdrive-round-trip-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    // Two splits on two towns, 12 s logs, a camera and a LiDAR.
    const WorldPreset preset = parse_world_preset(nlohmann::json::parse(R"({
      "name": "round-trip", "seed": 11,
      "splits": {"train": {"towns": 1, "logs_per_town": 1}, "test": {"towns": 1, "logs_per_town": 2}},
      "simulation": {"duration_s": 12},
      "sensors": {"cameras": [{"name": "cam_f0", "width": 64, "height": 36}], "lidar": {"azimuth_steps": 90}}
    })"),
                                                  "round-trip.json");
    generate_dataset(preset, original(), 2);
    export_navsim({original(), (dir_ / "navsim").string(), {}, true});
    for (const std::string split : {"train", "test"}) {
      NavsimImportOptions o;
      o.logs_dir = (dir_ / "navsim" / "navsim_logs" / split).string();
      o.maps_root = (dir_ / "navsim" / "maps").string();
      o.sensors_dir = (dir_ / "navsim" / "sensor_blobs" / split).string();
      o.lidar = true;
      o.filter_name = (dir_ / "navsim" / "scene_filter" / (split + ".yaml")).string();
      o.filter = read_scene_filter(o.filter_name);
      o.split = split;
      o.out = (dir_ / (split + ".sqlite")).string();
      import_navsim(o);
    }
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static std::string original() { return (dir_ / "original.sqlite").string(); }
  static fs::path dir_;
};
fs::path RoundTrip::dir_;

TEST_F(RoundTrip, MapsFramesAndScenesComeBackUnchanged) {
  const Dataset a(original());
  for (const std::string split : {"train", "test"}) {
    const Dataset b((dir_ / (split + ".sqlite")).string());
    EXPECT_EQ(a.scene_tokens(split), b.scene_tokens(split));
    for (const std::string& token : b.scene_tokens(split))
      EXPECT_NO_THROW(b.scene(token, SensorRequest{{"cam_f0"}, true, {0, 1, 2, 3}}));
    ASSERT_EQ(a.log_names(split), b.log_names(split));
    for (const std::string& name : a.log_names(split)) {
      const Log la = a.log(name, true, true), lb = b.log(name, true, true);
      EXPECT_EQ(la.map_name, lb.map_name);
      EXPECT_EQ(la.vehicle_name, lb.vehicle_name);
      expect_same_map(*a.map(la.map_name), *b.map(lb.map_name));
      ASSERT_EQ(la.frames.size(), lb.frames.size());
      for (size_t i = 0; i < la.frames.size(); ++i) {
        Frame fa = la.frames[i], fb = lb.frames[i];
        // NAVSIM's traffic lights are (id, is_red): other states come back green.
        for (TrafficLightStatus& l : fa.traffic_lights)
          if (!l.is_red()) l.state = TrafficLightState::green;
        EXPECT_EQ(fa.ego.pose.heading, fb.ego.pose.heading) << name << " frame " << i;
        EXPECT_EQ(fa.ego.pose.x, fb.ego.pose.x) << name << " frame " << i;
        EXPECT_EQ(fa.annotations.size(), fb.annotations.size()) << name << " frame " << i;
        for (size_t k = 0; k < std::min(fa.annotations.size(), fb.annotations.size()); ++k) {
          EXPECT_EQ(fa.annotations[k].velocity.x, fb.annotations[k].velocity.x);
          EXPECT_EQ(fa.annotations[k].box.heading, fb.annotations[k].box.heading);
        }
        EXPECT_EQ(fa.qa.size(), fb.qa.size());
        EXPECT_EQ(fa.traffic_lights.size(), fb.traffic_lights.size());
        EXPECT_EQ(fa.command, fb.command);
        EXPECT_TRUE(encode_frame(fa, "a") == encode_frame(fb, "a")) << name << " frame " << i;
        // The import copies the sensors of the scenes' history frames only.
        if (fb.sensors.empty()) continue;
        ASSERT_EQ(fa.sensors.cameras.size(), fb.sensors.cameras.size());
        for (size_t k = 0; k < fa.sensors.cameras.size(); ++k) {
          EXPECT_EQ(fa.sensors.cameras[k].jpeg, fb.sensors.cameras[k].jpeg);
          EXPECT_EQ(encode_calibration(fa.sensors.cameras[k].calibration, "", "a"),
                    encode_calibration(fb.sensors.cameras[k].calibration, "", "a"));
        }
        ASSERT_EQ(fa.sensors.lidar.has_value(), fb.sensors.lidar.has_value());
        if (fa.sensors.lidar) {
          EXPECT_EQ(fa.sensors.lidar->points, fb.sensors.lidar->points);
          EXPECT_EQ(fa.sensors.lidar->lidar2ego_translation, fb.sensors.lidar->lidar2ego_translation);
        }
      }
    }
  }
}

TEST_F(RoundTrip, TheDownloadHasNavsimsLayout) {
  const fs::path root = dir_ / "navsim";
  for (const char* location : {"us-nv-las-vegas-strip", "us-pa-pittsburgh-hazelwood", "us-ma-boston", "sg-one-north"})
    EXPECT_TRUE(fs::exists(root / "maps" / location / "nuplan-maps-v1.0" / "map.gpkg")) << location;
  EXPECT_TRUE(fs::exists(root / "maps" / "nuplan-maps-v1.0.json"));
  const Dataset a(original());
  const std::string log = a.log_names("test").front();
  EXPECT_TRUE(fs::exists(root / "navsim_logs" / "test" / (log + ".pkl")));
  const std::string token = a.log(log).frames.front().token;
  EXPECT_TRUE(fs::exists(root / "sensor_blobs" / "test" / log / "CAM_F0" / (token + ".jpg")));
  EXPECT_TRUE(fs::exists(root / "sensor_blobs" / "test" / log / "MergedPointCloud" / (token + ".pcd")));
  EXPECT_THROW(export_navsim({original(), root.string(), {}, true}), Error);  // exists already
}

}  // namespace
}  // namespace sgdrive
