#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <thread>

#include "common/atomic_file.h"
#include "common/error.h"
#include "scene/dataset.h"
#include "scene/serialize.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;

// ---- Fixtures: a hand-made map with every layer non-empty, and logs that use it ----

Ring rectangle(double x0, double y0, double x1, double y1) { return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}; }

// Lanes 1, 2 (roadblock 10) -> lane connector 31 (roadblock connector 30, intersection 40) -> lane 3
// (roadblock 20).
std::unique_ptr<Map> make_map(const std::string& name) {
  auto m = std::make_unique<Map>();
  m->name = name;
  Lane l1;
  l1.id = 1;
  l1.roadblock_id = 10;
  l1.lane_index = 0;
  l1.baseline = Polyline({{0, 1.75}, {25.125, 1.8}, {50, 1.75}});
  l1.polygon = rectangle(0, 0, 50, 3.5);
  l1.speed_limit_mps = 13.9;
  l1.right_neighbor = 2;
  l1.left_boundary = 60;
  l1.right_boundary = 61;
  l1.successors = {31};
  Lane l2;
  l2.id = 2;
  l2.roadblock_id = 10;
  l2.lane_index = 1;
  l2.baseline = Polyline({{0, -1.75}, {50, -1.75}});
  l2.polygon = rectangle(0, -3.5, 50, 0);
  l2.speed_limit_mps = 13.9;
  l2.left_neighbor = 1;
  l2.left_boundary = 61;
  l2.right_boundary = 60;
  Lane l3;
  l3.id = 3;
  l3.roadblock_id = 20;
  l3.baseline = Polyline({{71.75, 10}, {71.8, 35.3}, {71.75, 60.123456789}});
  l3.polygon = rectangle(70, 10, 73.5, 60.2);
  l3.speed_limit_mps = 8.333;
  l3.predecessors = {31};
  m->lanes = {l1, l2, l3};

  LaneConnector c;
  c.id = 31;
  c.roadblock_connector_id = 30;
  c.exit_lane = 1;
  c.entry_lane = 3;
  c.baseline = Polyline({{50, 1.75}, {65, 4}, {71.75, 10}});
  c.polygon = {{50, 0}, {66, 2}, {73.5, 10}, {70, 10}, {64, 5.5}, {50, 3.5}};
  c.speed_limit_mps = 5.5;
  c.turn = TurnType::left;
  c.has_traffic_light = true;
  c.stop_line_ids = {50};
  m->lane_connectors = {c};

  Roadblock r10;
  r10.id = 10;
  r10.polygon = rectangle(0, -3.5, 50, 3.5);
  r10.lane_ids = {1, 2};
  r10.successors = {30};
  Roadblock r20;
  r20.id = 20;
  r20.polygon = rectangle(70, 10, 73.5, 60.2);
  r20.lane_ids = {3};
  r20.predecessors = {30};
  m->roadblocks = {r10, r20};

  RoadblockConnector rc;
  rc.id = 30;
  rc.polygon = c.polygon;
  rc.lane_connector_ids = {31};
  rc.from_roadblock = 10;
  rc.to_roadblock = 20;
  rc.intersection_id = 40;
  m->roadblock_connectors = {rc};

  m->intersections = {{40, rectangle(50, -3.5, 75, 10)}};
  m->crosswalks = {{41, rectangle(47, -3.5, 49.5, 3.5)}};
  m->walkways = {{42, rectangle(0, 3.5, 50, 5.5)}};
  m->carpark_areas = {{43, rectangle(-30, 10, -10, 30)}};
  m->stop_lines = {{50, StopLineType::traffic_light, rectangle(49.5, 0, 50, 3.5)}};
  m->boundaries = {{60, BoundaryType::road_edge, Polyline({{0, 3.5}, {50, 3.5}})},
                   {61, BoundaryType::lane_dashed, Polyline({{0, 0}, {50, 0.01}})}};
  m->finalize();  // as generators and loaders hand maps to the writer
  return m;
}

constexpr int kCameraWidth = 32, kCameraHeight = 16;

// A smooth gradient, so that JPEG at high quality stays close.
Image gradient(int shift) {
  Image im(kCameraWidth, kCameraHeight);
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x) {
      uint8_t* p = im.at(x, y);
      p[0] = static_cast<uint8_t>(6 * x + shift);
      p[1] = static_cast<uint8_t>(12 * y);
      p[2] = 128;
    }
  return im;
}

int lidar_points(int frame) { return 50 + 2 * frame; }

// Frame i of log number `log_number`: every field non-default, doubles not short decimals.
// Annotations: vehicles veh-0 and veh-1 in every frame, pedestrian ped-0 on even frames, traffic
// cone cone-0 from frame 10 on. Frame 5 has no route.
Frame make_frame(int log_number, int i, bool camera, bool lidar) {
  Frame f;
  f.token = fmt::format("{:02x}{:014x}", log_number, 0xabc000 + i);
  f.timestamp_us = 1620000000000000 + 500000 * int64_t(i);
  f.ego.pose = {1000.125 + 3.3 * i, -250.5 + 0.1 * i, 0.01 * i - 0.3};
  f.ego.velocity = {6.5 + 0.01 * i, 0.02};
  f.ego.acceleration = {0.3, -0.05 * i};
  f.command = static_cast<DrivingCommand>(i % 4);
  auto annotate = [&](AgentClass cls, const std::string& track, double x) {
    Annotation a;
    a.cls = cls;
    a.box = {x + 0.1 * i, -3.25, 0.8, 4.6, 1.9, 1.6, 0.1 * i - 1.0};
    a.velocity = {5.5, -0.1 * i};
    a.track_token = track;
    a.instance_token = fmt::format("inst-{}-{}-{}", log_number, i, track);
    f.annotations.push_back(a);
  };
  annotate(AgentClass::vehicle, "veh-0", 10.5);
  annotate(AgentClass::vehicle, "veh-1", -7.25);
  if (i % 2 == 0) annotate(AgentClass::pedestrian, "ped-0", 3.0);
  if (i >= 10) annotate(AgentClass::traffic_cone, "cone-0", 20.0);
  f.traffic_lights = {{31, static_cast<TrafficLightState>(i % 4)}, {32, TrafficLightState::red}};
  if (i != 5) f.roadblock_ids = {10, 30, 20};
  f.qa = {{"perception", "How many vehicles are within 30 m?", "2"},
          {"planning", "What should the ego do?", fmt::format("Keep the lane (frame {}, über-careful)", i)}};
  if (camera) {
    CameraImage cam;
    cam.name = "cam_f0";
    cam.calibration.width = kCameraWidth;
    cam.calibration.height = kCameraHeight;
    cam.calibration.intrinsics = {20.5, 0, 16, 0, 20.5, 8, 0, 0, 1};
    cam.calibration.sensor2ego_rotation = {0, 0, 1, -1, 0, 0, 0, -1, 0};
    cam.calibration.sensor2ego_translation = {1.5, 0.01 * i, 1.6};
    cam.calibration.distortion = {0.01, -0.002};
    cam.image = gradient(i);
    f.sensors.cameras.push_back(std::move(cam));
  }
  if (lidar) {
    LidarPointCloud cloud;
    cloud.lidar2ego_rotation = {0.999, -0.01, 0, 0.01, 0.999, 0, 0, 0, 1};
    cloud.lidar2ego_translation = {0.4, 0, 1.9};
    for (int j = 0; j < lidar_points(i); ++j)
      for (float v : {0.5f * j, -0.25f * j + i, 0.1f, j / 100.0f}) cloud.points.push_back(v);
    f.sensors.lidar = std::move(cloud);
  }
  return f;
}

Log make_log(int log_number, const std::string& map_name, int num_frames, bool camera, bool lidar) {
  Log log;
  log.name = fmt::format("log-{}", log_number);
  log.map_name = map_name;
  log.vehicle_name = "pacifica-" + std::to_string(log_number);
  for (int i = 0; i < num_frames; ++i) log.frames.push_back(make_frame(log_number, i, camera, lidar));
  return log;
}

// ---- Comparisons, field by field ----

void expect_maps_equal(const Map& a, const Map& b) {
  EXPECT_EQ(a.name, b.name);
  ASSERT_EQ(a.lanes.size(), b.lanes.size());
  for (size_t i = 0; i < a.lanes.size(); ++i) {
    const Lane &x = a.lanes[i], &y = b.lanes[i];
    EXPECT_EQ(x.id, y.id);
    EXPECT_EQ(x.roadblock_id, y.roadblock_id);
    EXPECT_EQ(x.lane_index, y.lane_index);
    EXPECT_EQ(x.baseline.points(), y.baseline.points());
    EXPECT_EQ(x.baseline.arc_lengths(), y.baseline.arc_lengths());
    EXPECT_EQ(x.polygon, y.polygon);
    EXPECT_EQ(x.speed_limit_mps, y.speed_limit_mps);
    EXPECT_EQ(x.left_neighbor, y.left_neighbor);
    EXPECT_EQ(x.right_neighbor, y.right_neighbor);
    EXPECT_EQ(x.left_boundary, y.left_boundary);
    EXPECT_EQ(x.right_boundary, y.right_boundary);
    EXPECT_EQ(x.successors, y.successors);
    EXPECT_EQ(x.predecessors, y.predecessors);
  }
  ASSERT_EQ(a.lane_connectors.size(), b.lane_connectors.size());
  for (size_t i = 0; i < a.lane_connectors.size(); ++i) {
    const LaneConnector &x = a.lane_connectors[i], &y = b.lane_connectors[i];
    EXPECT_EQ(x.id, y.id);
    EXPECT_EQ(x.roadblock_connector_id, y.roadblock_connector_id);
    EXPECT_EQ(x.exit_lane, y.exit_lane);
    EXPECT_EQ(x.entry_lane, y.entry_lane);
    EXPECT_EQ(x.baseline.points(), y.baseline.points());
    EXPECT_EQ(x.polygon, y.polygon);
    EXPECT_EQ(x.speed_limit_mps, y.speed_limit_mps);
    EXPECT_EQ(x.turn, y.turn);
    EXPECT_EQ(x.has_traffic_light, y.has_traffic_light);
    EXPECT_EQ(x.stop_line_ids, y.stop_line_ids);
  }
  ASSERT_EQ(a.roadblocks.size(), b.roadblocks.size());
  for (size_t i = 0; i < a.roadblocks.size(); ++i) {
    const Roadblock &x = a.roadblocks[i], &y = b.roadblocks[i];
    EXPECT_EQ(x.id, y.id);
    EXPECT_EQ(x.polygon, y.polygon);
    EXPECT_EQ(x.lane_ids, y.lane_ids);
    EXPECT_EQ(x.successors, y.successors);
    EXPECT_EQ(x.predecessors, y.predecessors);
  }
  ASSERT_EQ(a.roadblock_connectors.size(), b.roadblock_connectors.size());
  for (size_t i = 0; i < a.roadblock_connectors.size(); ++i) {
    const RoadblockConnector &x = a.roadblock_connectors[i], &y = b.roadblock_connectors[i];
    EXPECT_EQ(x.id, y.id);
    EXPECT_EQ(x.polygon, y.polygon);
    EXPECT_EQ(x.lane_connector_ids, y.lane_connector_ids);
    EXPECT_EQ(x.from_roadblock, y.from_roadblock);
    EXPECT_EQ(x.to_roadblock, y.to_roadblock);
    EXPECT_EQ(x.intersection_id, y.intersection_id);
  }
  auto expect_areas = [](const std::vector<MapArea>& x, const std::vector<MapArea>& y) {
    ASSERT_EQ(x.size(), y.size());
    for (size_t i = 0; i < x.size(); ++i) {
      EXPECT_EQ(x[i].id, y[i].id);
      EXPECT_EQ(x[i].polygon, y[i].polygon);
    }
  };
  expect_areas(a.intersections, b.intersections);
  expect_areas(a.crosswalks, b.crosswalks);
  expect_areas(a.walkways, b.walkways);
  expect_areas(a.carpark_areas, b.carpark_areas);
  ASSERT_EQ(a.stop_lines.size(), b.stop_lines.size());
  for (size_t i = 0; i < a.stop_lines.size(); ++i) {
    EXPECT_EQ(a.stop_lines[i].id, b.stop_lines[i].id);
    EXPECT_EQ(a.stop_lines[i].type, b.stop_lines[i].type);
    EXPECT_EQ(a.stop_lines[i].polygon, b.stop_lines[i].polygon);
  }
  ASSERT_EQ(a.boundaries.size(), b.boundaries.size());
  for (size_t i = 0; i < a.boundaries.size(); ++i) {
    EXPECT_EQ(a.boundaries[i].id, b.boundaries[i].id);
    EXPECT_EQ(a.boundaries[i].type, b.boundaries[i].type);
    EXPECT_EQ(a.boundaries[i].line.points(), b.boundaries[i].line.points());
  }
}

// Everything but sensors, exactly.
void expect_frames_equal(const Frame& a, const Frame& b) {
  EXPECT_EQ(a.token, b.token);
  EXPECT_EQ(a.timestamp_us, b.timestamp_us);
  EXPECT_EQ(a.ego.pose.x, b.ego.pose.x);
  EXPECT_EQ(a.ego.pose.y, b.ego.pose.y);
  EXPECT_EQ(a.ego.pose.heading, b.ego.pose.heading);
  EXPECT_EQ(a.ego.velocity, b.ego.velocity);
  EXPECT_EQ(a.ego.acceleration, b.ego.acceleration);
  EXPECT_EQ(a.command, b.command);
  ASSERT_EQ(a.annotations.size(), b.annotations.size());
  for (size_t i = 0; i < a.annotations.size(); ++i) {
    const Annotation &x = a.annotations[i], &y = b.annotations[i];
    EXPECT_EQ(x.cls, y.cls);
    EXPECT_EQ(std::vector<double>({x.box.x, x.box.y, x.box.z, x.box.length, x.box.width, x.box.height, x.box.heading}),
              std::vector<double>({y.box.x, y.box.y, y.box.z, y.box.length, y.box.width, y.box.height, y.box.heading}));
    EXPECT_EQ(x.velocity, y.velocity);
    EXPECT_EQ(x.track_token, y.track_token);
    EXPECT_EQ(x.instance_token, y.instance_token);
  }
  ASSERT_EQ(a.traffic_lights.size(), b.traffic_lights.size());
  for (size_t i = 0; i < a.traffic_lights.size(); ++i) {
    EXPECT_EQ(a.traffic_lights[i].lane_connector_id, b.traffic_lights[i].lane_connector_id);
    EXPECT_EQ(a.traffic_lights[i].state, b.traffic_lights[i].state);
  }
  EXPECT_EQ(a.roadblock_ids, b.roadblock_ids);
  ASSERT_EQ(a.qa.size(), b.qa.size());
  for (size_t i = 0; i < a.qa.size(); ++i) {
    EXPECT_EQ(a.qa[i].category, b.qa[i].category);
    EXPECT_EQ(a.qa[i].question, b.qa[i].question);
    EXPECT_EQ(a.qa[i].answer, b.qa[i].answer);
  }
}

void expect_camera_equal(const CameraImage& a, const CameraImage& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.calibration.width, b.calibration.width);
  EXPECT_EQ(a.calibration.height, b.calibration.height);
  EXPECT_EQ(a.calibration.intrinsics, b.calibration.intrinsics);
  EXPECT_EQ(a.calibration.sensor2ego_rotation, b.calibration.sensor2ego_rotation);
  EXPECT_EQ(a.calibration.sensor2ego_translation, b.calibration.sensor2ego_translation);
  EXPECT_EQ(a.calibration.distortion, b.calibration.distortion);
  ASSERT_EQ(a.image.width, b.image.width);
  ASSERT_EQ(a.image.height, b.image.height);
  ASSERT_EQ(a.image.channels, b.image.channels);
  // JPEG at quality 95 on this smooth gradient: measured mean 0.7, max 3 grey levels.
  double total = 0;
  int worst = 0;
  for (size_t i = 0; i < a.image.pixels.size(); ++i) {
    int d = std::abs(int(a.image.pixels[i]) - int(b.image.pixels[i]));
    total += d;
    worst = std::max(worst, d);
  }
  EXPECT_LT(total / a.image.pixels.size(), 1.5);
  EXPECT_LE(worst, 8);
}

// Points are stored quantised (serialize.h): coordinates to max|coordinate| / 32767, intensities to
// max intensity / 255, so each value may move by half a step.
void expect_lidar_equal(const LidarPointCloud& a, const LidarPointCloud& b) {
  EXPECT_EQ(a.lidar2ego_rotation, b.lidar2ego_rotation);
  EXPECT_EQ(a.lidar2ego_translation, b.lidar2ego_translation);
  ASSERT_EQ(a.points.size(), b.points.size());
  float max_coordinate = 0, max_intensity = 0;
  for (size_t i = 0; i < b.points.size(); ++i)
    (i % 4 == 3 ? max_intensity : max_coordinate) = std::max(i % 4 == 3 ? max_intensity : max_coordinate,
                                                             std::abs(b.points[i]));
  for (size_t i = 0; i < b.points.size(); ++i) {
    double step = i % 4 == 3 ? max_intensity / 255.0 : max_coordinate / 32767.0;
    ASSERT_NEAR(a.points[i], b.points[i], step / 2 + 1e-6) << "value " << i;
  }
}

// ---- Files ----

class DatasetTest : public ::testing::Test {
 protected:
  static constexpr int kJpegQuality = 95;
  static constexpr int kFramesA = 20, kFramesB = 16;

  void SetUp() override {
    const char* test = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    dir_ = fs::temp_directory_path() / fmt::format("sgdrive-dataset-{}-{}", ::getpid(), test);
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string file(const std::string& name) const { return (dir_ / name).string(); }

  // Log A (train, map town-a): camera and LiDAR. Log B (test, map town-b): camera only.
  std::string write_dataset(const std::string& name) {
    std::string path = file(name);
    DatasetWriter w(path);
    w.put_map(*map_a_);
    w.put_map(*map_b_);
    w.put_log(*DatasetWriter::encode(log_a_, "train", kJpegQuality));
    w.put_log(*DatasetWriter::encode(log_b_, "test", kJpegQuality));
    w.put_scenes(scene_windows(log_a_, "train"));
    w.put_scenes(scene_windows(log_b_, "test", 2));
    w.put_filtered(filtered_);
    w.set_info(info_);
    w.commit();
    return path;
  }

  fs::path dir_;
  std::unique_ptr<Map> map_a_ = make_map("town-a"), map_b_ = make_map("town-b");
  Log log_a_ = make_log(1, "town-a", kFramesA, true, true);
  Log log_b_ = make_log(2, "town-b", kFramesB, true, false);
  std::vector<FilteredScene> filtered_ = {{"0100000000abc009", "log-1", "train", "stationary ego"},
                                          {"0200000000abc004", "log-2", "test", "solved by constant velocity"}};
  nlohmann::json info_ = {{"preset", "tiny"}, {"seed", 42}, {"towns", {"town-a", "town-b"}}};
};

void sqlite_exec(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* error = nullptr;
  int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &error);
  std::string message = error ? error : "";
  sqlite3_free(error);
  sqlite3_close(db);
  ASSERT_EQ(rc, SQLITE_OK) << message;
}

// Replaces one blob through SQLite (the file itself stays a valid database).
void rewrite_blob(const std::string& path, const std::string& table, int64_t rowid,
                  const std::function<void(std::string&)>& change) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  sqlite3_stmt* s = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db, ("SELECT data FROM " + table + " WHERE rowid = ?").c_str(), -1, &s, nullptr),
            SQLITE_OK);
  sqlite3_bind_int64(s, 1, rowid);
  ASSERT_EQ(sqlite3_step(s), SQLITE_ROW);
  std::string blob(static_cast<const char*>(sqlite3_column_blob(s, 0)), sqlite3_column_bytes(s, 0));
  sqlite3_finalize(s);
  change(blob);
  ASSERT_EQ(sqlite3_prepare_v2(db, ("UPDATE " + table + " SET data = ? WHERE rowid = ?").c_str(), -1, &s, nullptr),
            SQLITE_OK);
  sqlite3_bind_blob(s, 1, blob.data(), static_cast<int>(blob.size()), SQLITE_TRANSIENT);
  sqlite3_bind_int64(s, 2, rowid);
  ASSERT_EQ(sqlite3_step(s), SQLITE_DONE);
  sqlite3_finalize(s);
  sqlite3_close(db);
}

template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

// ---- Round trips ----

TEST_F(DatasetTest, RoundTripsEveryField) {
  Dataset d(write_dataset("d.sqlite"));
  EXPECT_EQ(d.info(), info_);
  EXPECT_EQ(d.splits(), (std::vector<std::string>{"test", "train"}));
  EXPECT_EQ(d.log_names("train"), std::vector<std::string>{"log-1"});
  EXPECT_EQ(d.log_names("test"), std::vector<std::string>{"log-2"});

  for (const Log* original : {&log_a_, &log_b_}) {
    Log log = d.log(original->name, true);
    EXPECT_EQ(log.name, original->name);
    EXPECT_EQ(log.map_name, original->map_name);
    EXPECT_EQ(log.vehicle_name, original->vehicle_name);
    ASSERT_EQ(log.frames.size(), original->frames.size());
    for (size_t i = 0; i < log.frames.size(); ++i) {
      SCOPED_TRACE(fmt::format("{} frame {}", log.name, i));
      const Frame &got = log.frames[i], &want = original->frames[i];
      expect_frames_equal(got, want);
      ASSERT_EQ(got.sensors.cameras.size(), 1u);
      expect_camera_equal(got.sensors.cameras[0], want.sensors.cameras[0]);
      ASSERT_EQ(got.sensors.lidar.has_value(), want.sensors.lidar.has_value());
      if (want.sensors.lidar) expect_lidar_equal(*got.sensors.lidar, *want.sensors.lidar);
    }
    EXPECT_TRUE(d.log(original->name).frames.at(0).sensors.empty());
  }

  expect_maps_equal(*d.map("town-a"), *map_a_);
  EXPECT_EQ(d.map("town-a"), d.map("town-a"));  // cached
  EXPECT_NE(d.map("town-a")->lane(3), nullptr);

  ASSERT_EQ(d.filtered().size(), filtered_.size());
  for (size_t i = 0; i < filtered_.size(); ++i) {
    EXPECT_EQ(d.filtered()[i].token, filtered_[i].token);
    EXPECT_EQ(d.filtered()[i].log_name, filtered_[i].log_name);
    EXPECT_EQ(d.filtered()[i].split, filtered_[i].split);
    EXPECT_EQ(d.filtered()[i].reason, filtered_[i].reason);
  }

  // Boxes over all frames (make_frame's comment): 2 vehicles a frame, a pedestrian every other
  // frame, a cone from frame 10 on.
  auto counts = [](int64_t frames) {
    return std::map<std::string, int64_t>{{"vehicle", 2 * frames}, {"pedestrian", (frames + 1) / 2},
                                          {"bicycle", 0}, {"traffic_cone", frames - 10}, {"barrier", 0},
                                          {"czone_sign", 0}, {"generic_object", 0}};
  };
  EXPECT_EQ(d.agent_counts(), (std::map<std::string, std::map<std::string, int64_t>>{{"train", counts(kFramesA)},
                                                                                      {"test", counts(kFramesB)}}));

  // Mean LiDAR points over log A: 50 + 2 * mean(0..19) = 69.
  EXPECT_EQ(d.sensor_summary(), (std::map<std::string, std::string>{
                                    {"cam_f0", fmt::format("32x16, {} frames", kFramesA + kFramesB)},
                                    {"lidar", "69 points per frame (mean), 20 frames"}}));
}

TEST_F(DatasetTest, SameInputsGiveTheSameFile) {
  EXPECT_EQ(read_file(write_dataset("one.sqlite")), read_file(write_dataset("two.sqlite")));
}

TEST_F(DatasetTest, ScenesAreWindowsWithRequestedSensorsOnly) {
  Dataset d(write_dataset("d.sqlite"));
  // Log A, 20 frames, stride 1: first frames 0..6 are full windows; frame 5 has no route, so the
  // window starting at 2 is dropped. Log B, 16 frames, stride 2: first frames 0 and 2, the latter
  // dropped for the same reason.
  std::vector<SceneMetadata> train = d.scenes("train");
  std::vector<int> firsts;
  for (const auto& s : train) firsts.push_back(s.first_frame);
  EXPECT_EQ(firsts, (std::vector<int>{0, 1, 3, 4, 5, 6}));
  ASSERT_EQ(d.scene_tokens("train").size(), train.size());
  for (size_t i = 0; i < train.size(); ++i) {
    EXPECT_EQ(d.scene_tokens("train")[i], train[i].token);
    EXPECT_EQ(train[i].token, log_a_.frames[train[i].first_frame + 3].token);
    EXPECT_EQ(train[i].log_name, "log-1");
    EXPECT_EQ(train[i].map_name, "town-a");
    EXPECT_EQ(train[i].split, "train");
  }
  ASSERT_EQ(d.scenes("test").size(), 1u);
  EXPECT_EQ(d.scenes("test")[0].first_frame, 0);

  const SceneMetadata& meta = train[2];  // first frame 3
  SensorRequest request{{"cam_f0"}, true, {0, 3}};
  Scene s = d.scene(meta.token, request);
  EXPECT_EQ(s.metadata.token, meta.token);
  EXPECT_EQ(s.metadata.log_name, "log-1");
  EXPECT_EQ(s.metadata.map_name, "town-a");
  EXPECT_EQ(s.metadata.split, "train");
  EXPECT_EQ(s.metadata.first_frame, 3);
  ASSERT_EQ(s.frames.size(), size_t(Scene::kNumFrames));
  EXPECT_EQ(s.current().token, meta.token);
  EXPECT_EQ(s.map, d.map("town-a"));
  for (int k = 0; k < Scene::kNumFrames; ++k) {
    SCOPED_TRACE(k);
    const Frame& want = log_a_.frames[3 + k];
    expect_frames_equal(s.frames[k], want);
    bool requested = k == 0 || k == 3;
    EXPECT_EQ(s.frames[k].sensors.cameras.size(), requested ? 1u : 0u);
    EXPECT_EQ(s.frames[k].sensors.lidar.has_value(), requested);
    if (requested) {
      expect_camera_equal(s.frames[k].sensors.cameras[0], want.sensors.cameras[0]);
      expect_lidar_equal(*s.frames[k].sensors.lidar, *want.sensors.lidar);
    }
  }
  Scene bare = d.scene(meta.token);
  for (const Frame& f : bare.frames) EXPECT_TRUE(f.sensors.empty());
  Scene lidar_only = d.scene(meta.token, {{}, true, {3}});
  EXPECT_TRUE(lidar_only.frames[3].sensors.cameras.empty());
  EXPECT_TRUE(lidar_only.frames[3].sensors.lidar.has_value());

  std::string path = d.path();
  std::string e = error_of([&] { d.scene("ffffffffffffffff"); });
  EXPECT_NE(e.find("ffffffffffffffff"), std::string::npos) << e;
  EXPECT_NE(e.find(path), std::string::npos) << e;
  e = error_of([&] { d.scene(meta.token, {{"cam_f0"}, false, {14}}); });
  EXPECT_NE(e.find("frame 14"), std::string::npos) << e;
  e = error_of([&] { d.scene(meta.token, {{"cam_b0"}, false, {3}}); });
  EXPECT_NE(e.find("cam_b0"), std::string::npos) << e;
  e = error_of([&] { d.scene(d.scene_tokens("test")[0], {{}, true, {0}}); });  // log B has no LiDAR
  EXPECT_NE(e.find("lidar"), std::string::npos) << e;
  e = error_of([&] { d.scene_tokens("navtset"); });
  EXPECT_NE(e.find("navtset"), std::string::npos) << e;
  EXPECT_NE(e.find("test, train"), std::string::npos) << e;
  e = error_of([&] { d.log("log-9"); });
  EXPECT_NE(e.find("log-9"), std::string::npos) << e;
  e = error_of([&] { d.map("nowhere"); });
  EXPECT_NE(e.find("nowhere"), std::string::npos) << e;
}

TEST_F(DatasetTest, ConcurrentReadsMatchSequentialReads) {
  std::string path = write_dataset("d.sqlite");
  SensorRequest request{{"cam_f0"}, true, {0, 1, 2, 3}};
  // A byte digest of everything a scene holds.
  auto digest = [&](const Dataset& d, const std::string& token) {
    Scene s = d.scene(token, request);
    std::string out = s.metadata.token + s.metadata.log_name + s.map->name;
    for (const Frame& f : s.frames) {
      out += encode_frame(f, "digest");
      for (const CameraImage& c : f.sensors.cameras)
        out.append(reinterpret_cast<const char*>(c.image.pixels.data()), c.image.pixels.size());
      if (f.sensors.lidar)
        out.append(reinterpret_cast<const char*>(f.sensors.lidar->points.data()), f.sensors.lidar->points.size() * 4);
    }
    return out;
  };
  std::vector<std::string> tokens = Dataset(path).scene_tokens("train");
  std::vector<std::string> expected;
  {
    Dataset d(path);
    for (const auto& t : tokens) expected.push_back(digest(d, t));
  }
  Dataset shared(path);  // fresh: threads race on the first map load too
  constexpr int kThreads = 4, kRounds = 5;
  std::vector<std::vector<std::string>> got(kThreads, std::vector<std::string>(tokens.size()));
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back([&, t] {
      for (int r = 0; r < kRounds; ++r)
        for (size_t i = 0; i < tokens.size(); ++i) {
          size_t k = (i + t) % tokens.size();  // threads start at different scenes
          got[t][k] = digest(shared, tokens[k]);
        }
    });
  for (auto& th : threads) th.join();
  for (int t = 0; t < kThreads; ++t) EXPECT_EQ(got[t], expected) << "thread " << t;
}

// ---- Atomicity and validation on write ----

TEST_F(DatasetTest, UncommittedWriterLeavesNothing) {
  std::string path = file("never.sqlite");
  {
    DatasetWriter w(path);
    w.put_map(*map_a_);
    w.put_log(*DatasetWriter::encode(log_a_, "train"));
  }
  EXPECT_FALSE(fs::exists(path));
  EXPECT_TRUE(fs::is_empty(dir_));  // no temp file either
}

TEST_F(DatasetTest, WriterRejectsInconsistentInput) {
  DatasetWriter w(file("bad.sqlite"));
  w.put_map(*map_a_);
  auto encoded = DatasetWriter::encode(log_a_, "train");
  EXPECT_NE(error_of([&] { w.put_scenes(scene_windows(log_a_, "train")); }).find("was not put"), std::string::npos);
  w.put_log(*encoded);
  EXPECT_NE(error_of([&] { w.put_log(*encoded); }).find("put twice"), std::string::npos);
  EXPECT_NE(error_of([&] { w.put_map(*map_a_); }).find("put twice"), std::string::npos);

  std::vector<SceneMetadata> scenes = scene_windows(log_a_, "train");
  SceneMetadata wrong_token = scenes[0];
  wrong_token.token = log_a_.frames[0].token;
  EXPECT_NE(error_of([&] { w.put_scenes({wrong_token}); }).find("not that of frame 3"), std::string::npos);
  SceneMetadata too_late = scenes[0];
  too_late.first_frame = kFramesA - 13;
  EXPECT_NE(error_of([&] { w.put_scenes({too_late}); }).find("does not fit"), std::string::npos);
  w.put_scenes(scenes);
  EXPECT_NE(error_of([&] { w.put_scenes({scenes[0]}); }).find("put twice"), std::string::npos);

  Log nan_log = make_log(3, "town-a", 2, false, false);
  nan_log.frames[1].ego.pose.heading = std::nan("");
  std::string e = error_of([&] { DatasetWriter::encode(nan_log, "train"); });
  EXPECT_NE(e.find("log-3 frame 1"), std::string::npos) << e;
  Log same_tokens = make_log(1, "town-a", 2, false, false);
  same_tokens.name = "log-copy";
  e = error_of([&] { w.put_log(*DatasetWriter::encode(same_tokens, "train")); });
  EXPECT_NE(e.find("already used by log log-1"), std::string::npos) << e;

  Log orphan = make_log(4, "town-z", 2, false, false);
  w.put_log(*DatasetWriter::encode(orphan, "train"));
  EXPECT_NE(error_of([&] { w.commit(); }).find("town-z"), std::string::npos);
}

// ---- Bad files on read ----

TEST_F(DatasetTest, BadFilesGiveOneErrorNamingThePath) {
  std::string good = write_dataset("good.sqlite");
  auto expect_open_error = [](const std::string& path, const std::string& why) {
    std::string e = error_of([&] { Dataset d(path); });
    EXPECT_NE(e.find(path), std::string::npos) << e;
    EXPECT_NE(e.find(why), std::string::npos) << e;
  };
  expect_open_error(file("missing.sqlite"), "no such");

  std::string noise(5000, '\0');
  std::mt19937 gen(7);
  for (char& c : noise) c = static_cast<char>(gen());
  write_file_atomic(file("noise.sqlite"), noise);
  expect_open_error(file("noise.sqlite"), "not an sgdrive dataset");
  write_file_atomic(file("empty.sqlite"), "");
  expect_open_error(file("empty.sqlite"), "not an sgdrive dataset");

  sqlite_exec(file("other.sqlite"), "CREATE TABLE foo(x INTEGER); INSERT INTO foo VALUES (1);");
  expect_open_error(file("other.sqlite"), "no meta table");
  sqlite_exec(file("other-meta.sqlite"),
              "CREATE TABLE meta(key TEXT, value); INSERT INTO meta VALUES ('format', 'gpkg');");
  expect_open_error(file("other-meta.sqlite"), "format");

  fs::copy_file(good, file("future.sqlite"));
  sqlite_exec(file("future.sqlite"), "UPDATE meta SET value = 99 WHERE key = 'version'");
  expect_open_error(file("future.sqlite"), "version 99");

  std::string bytes = read_file(good);
  write_file_atomic(file("truncated.sqlite"), bytes.substr(0, bytes.size() / 2));
  expect_open_error(file("truncated.sqlite"), "truncated");
  // Cut within the last page: the header still reads, the page count gives it away.
  write_file_atomic(file("short.sqlite"), bytes.substr(0, bytes.size() - 100));
  expect_open_error(file("short.sqlite"), "truncated");
  // Every page after the schema page overwritten: SQLite reports corruption, we name the file.
  std::string garbled = bytes;
  size_t page_size = 256 * static_cast<unsigned char>(bytes[16]) + static_cast<unsigned char>(bytes[17]);
  for (size_t i = page_size; i < garbled.size(); ++i) garbled[i] = static_cast<char>(gen());
  write_file_atomic(file("garbled.sqlite"), garbled);
  expect_open_error(file("garbled.sqlite"), "damaged dataset file");
}

TEST_F(DatasetTest, DamagedBlobsGiveErrorsNotCrashes) {
  std::string good = write_dataset("good.sqlite");
  std::string token = Dataset(good).scene_tokens("train")[0];  // frames 0..13 of log A: rowids 0..13
  struct Damage {
    std::string name, table;
    int64_t rowid;
    std::function<void(std::string&)> change;
    std::string expected;
  };
  std::vector<Damage> damages = {
      {"flipped frame byte", "frame", 5, [](std::string& b) { b[b.size() / 2] ^= 0x5A; }, "checksum"},
      {"truncated frame", "frame", 2, [](std::string& b) { b.resize(b.size() - 9); }, "checksum"},
      {"empty frame", "frame", 0, [](std::string& b) { b.clear(); }, "too short"},
      {"flipped map byte", "map", 1, [](std::string& b) { b[40] ^= 1; }, "checksum"},
      {"cut LiDAR", "sensor", 2, [](std::string& b) { b.resize(b.size() - 3); }, "checksum"},
      {"garbage JPEG", "sensor", 1, [](std::string& b) { b.assign(300, 'x'); }, "JPEG checksum mismatch"},
      // One flipped bit decodes to a different picture; the checksum tells.
      {"flipped JPEG bit", "sensor", 1, [](std::string& b) { b[b.size() / 2] ^= 0x10; }, "JPEG checksum mismatch"},
  };
  for (const Damage& damage : damages) {
    SCOPED_TRACE(damage.name);
    std::string path = file(damage.name + ".sqlite");
    fs::copy_file(good, path);
    rewrite_blob(path, damage.table, damage.rowid, damage.change);
    Dataset d(path);
    std::string e = error_of([&] { d.scene(token, {{"cam_f0"}, true, {0}}); });
    EXPECT_NE(e.find(path), std::string::npos) << e;
    EXPECT_NE(e.find(damage.expected), std::string::npos) << e;
  }
}

// ---- Blob envelope ----

TEST(DatasetSerialize, Crc32MatchesTheStandardCheckValue) {
  EXPECT_EQ(crc32("123456789"), 0xCBF43926u);  // the CRC-32/ISO-HDLC check value
  EXPECT_EQ(crc32(""), 0u);
}

TEST(DatasetSerialize, ReaderBoundsEveryRead) {
  ByteWriter w("TEST", 3, "test blob");
  w.u32(1000000);  // a count far beyond the blob
  w.f64(2.5);
  std::string blob = w.finish();
  ByteReader r(blob, "TEST", 3, "test blob");
  std::string e = error_of([&] { r.count(8); });
  EXPECT_NE(e.find("exceeds"), std::string::npos) << e;

  ByteReader again(blob, "TEST", 3, "test blob");
  again.u32();
  EXPECT_EQ(again.f64(), 2.5);
  e = error_of([&] { again.u8(); });
  EXPECT_NE(e.find("test blob: damaged data"), std::string::npos) << e;
  EXPECT_NE(error_of([&] { ByteReader(blob, "TEST", 4, "b"); }).find("version 3"), std::string::npos);
  EXPECT_NE(error_of([&] { ByteReader(blob, "SGFR", 3, "b"); }).find("expected a 'SGFR' blob"), std::string::npos);

  ByteReader unread(blob, "TEST", 3, "test blob");
  unread.u32();
  EXPECT_NE(error_of([&] { unread.finish(); }).find("8 unread bytes"), std::string::npos);
}

// Beyond the checksum: blobs changed and re-sealed with a matching CRC must still be read within
// bounds (run under ASan to see it), and most changes must be caught.
TEST(DatasetSerialize, ResealedDamagedBlobsAreReadWithinBounds) {
  std::unique_ptr<Map> map = make_map("fuzz");
  for (const std::string& blob : {encode_frame(make_frame(1, 12, false, false), "frame"), encode_map(*map)}) {
    std::string tag = blob.substr(0, 4);
    std::mt19937 gen(1);
    int errors = 0, trials = 1000;
    for (int trial = 0; trial < trials; ++trial) {
      std::string b = blob;
      if (trial % 2) {
        b.resize(6 + gen() % (b.size() - 10) + 4);  // cut the payload, keep room for the CRC
      } else {
        for (int k = 0; k < 3; ++k) b[6 + gen() % (b.size() - 10)] = static_cast<char>(gen());
      }
      uint32_t crc = crc32(std::string_view(b).substr(0, b.size() - 4));
      std::memcpy(&b[b.size() - 4], &crc, 4);
      try {
        if (tag == "SGFR") {
          decode_frame(b, "frame");
        } else {
          Map m;
          decode_map(b, "map", m);
        }
      } catch (const Error&) {
        ++errors;
      }
    }
    EXPECT_GT(errors, trials / 2) << tag;
  }
}

}  // namespace
}  // namespace sgdrive
