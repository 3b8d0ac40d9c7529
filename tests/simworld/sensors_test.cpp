// Camera renderer and LiDAR ray caster (docs/reference/simworld.md §5). Expected values come from the pinhole /
// ray geometry worked out here, never from the code under test.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "simworld/sensors.h"

namespace sgdrive {
namespace {

constexpr double kDeg = M_PI / 180;
// UTM-sized world coordinates: everything must be exact relative to the ego anyway.
constexpr double kX0 = 664213.0, kY0 = 3997420.0;

Ring rect(double x0, double y0, double x1, double y1) {
  return {{kX0 + x0, kY0 + y0}, {kX0 + x1, kY0 + y0}, {kX0 + x1, kY0 + y1}, {kX0 + x0, kY0 + y1}};
}

// One straight two-lane road along +x through the ego position: y in [-3.5, 3.5], a dashed centre
// line at y = 0, road edges (kerbs) at y = ±3.5.
std::unique_ptr<Map> straight_road() {
  auto map = std::make_unique<Map>();
  map->name = "straight";
  Roadblock rb;
  rb.id = 1;
  rb.polygon = rect(-200, -3.5, 400, 3.5);
  map->roadblocks.push_back(rb);
  auto line = [&](MapId id, BoundaryType type, double y) {
    map->boundaries.push_back({id, type, Polyline({{kX0 - 200, kY0 + y}, {kX0 + 400, kY0 + y}})});
  };
  line(10, BoundaryType::lane_dashed, 0);
  line(11, BoundaryType::road_edge, 3.5);
  line(12, BoundaryType::road_edge, -3.5);
  return map;
}

WorldSnapshot snapshot_at_origin() {
  WorldSnapshot s;
  s.ego.pose = SE2(kX0, kY0, 0);
  return s;
}

// An actor whose box is given in the ego frame of snapshot_at_origin().
Actor actor(AgentClass cls, double x, double y, double heading, double length, double width, double height,
            const std::string& token = "a") {
  Actor a;
  a.track_token = token;
  a.cls = cls;
  a.footprint = {SE2(kX0 + x, kY0 + y, heading), length, width};
  a.height = height;
  return a;
}

Photometry clean_photometry() {
  Photometry p;
  p.noise_std = 0;
  return p;
}

// ---------------------------------------------------------------------------------------------
// Camera model

TEST(CameraCalibration, IntrinsicsAndAxesFollowTheConfig) {
  CameraConfig c;
  c.width = 640, c.height = 360, c.hfov_deg = 90;
  CameraCalibration cal = camera_calibration(c);
  EXPECT_EQ(cal.width, 640);
  EXPECT_EQ(cal.height, 360);
  // fx = (W/2) / tan(45°) = 320.
  std::array<double, 9> K{320, 0, 320, 0, 320, 180, 0, 0, 1};
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(cal.intrinsics[i], K[i], 1e-9) << i;
  // Looking along ego +x: camera x (right) = ego -y, camera y (down) = ego -z, camera z = ego +x.
  std::array<double, 9> R{0, 0, 1, -1, 0, 0, 0, -1, 0};
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(cal.sensor2ego_rotation[i], R[i], 1e-12) << i;
  EXPECT_EQ(cal.sensor2ego_translation, (std::array<double, 3>{1.7, 0.0, 1.5}));

  // Yawed 90° to the left: the optical axis is ego +y, camera right is ego +x.
  c.yaw_deg = 90;
  cal = camera_calibration(c);
  std::array<double, 9> R_left{1, 0, 0, 0, 0, 1, 0, -1, 0};
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(cal.sensor2ego_rotation[i], R_left[i], 1e-12) << i;
}

TEST(CameraCalibration, NavsimFrontCameraMatchesNavsimFocalLength) {
  CameraConfig c = navsim_camera("cam_f0", 1920, 1080);
  // NAVSIM's cam_f0: fx ≈ 1545 px at 1920 px (docs/reference/navsim.md §11.1).
  EXPECT_NEAR(camera_calibration(c).intrinsics[0], 1545, 5);
  EXPECT_EQ(navsim_camera("cam_l0").yaw_deg, 55);
  EXPECT_EQ(navsim_camera("cam_b0").yaw_deg, 180);
  EXPECT_EQ(navsim_camera_names().size(), 8u);
  EXPECT_THROW(navsim_camera("cam_x9"), Error);
}

struct Pixel {
  double u, v;
};

// The hand projection a downstream user does: p_cam = R^T (p_ego - t), (u, v) = K p_cam / z.
Pixel project(const CameraCalibration& cal, double x, double y, double z) {
  const auto& R = cal.sensor2ego_rotation;
  const auto& t = cal.sensor2ego_translation;
  double d[3] = {x - t[0], y - t[1], z - t[2]};
  double c[3];
  for (int i = 0; i < 3; ++i) c[i] = R[i] * d[0] + R[3 + i] * d[1] + R[6 + i] * d[2];
  const auto& K = cal.intrinsics;
  return {K[0] * c[0] / c[2] + K[2], K[4] * c[1] / c[2] + K[5]};
}

// Convex hull (counter-clockwise in (u, v)) and signed distance from its boundary (> 0 inside).
std::vector<Pixel> hull(std::vector<Pixel> p) {
  std::sort(p.begin(), p.end(), [](Pixel a, Pixel b) { return a.u < b.u || (a.u == b.u && a.v < b.v); });
  auto turn = [](Pixel o, Pixel a, Pixel b) { return (a.u - o.u) * (b.v - o.v) - (a.v - o.v) * (b.u - o.u); };
  std::vector<Pixel> h(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && turn(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && turn(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

double inside_distance(const std::vector<Pixel>& h, double u, double v) {
  double d = 1e300;
  for (size_t i = 0; i < h.size(); ++i) {
    Pixel a = h[i], b = h[(i + 1) % h.size()];
    double len = std::hypot(b.u - a.u, b.v - a.v);
    d = std::min(d, ((b.u - a.u) * (v - a.v) - (b.v - a.v) * (u - a.u)) / len);
  }
  return d;
}

std::vector<Pixel> projected_corners(const CameraCalibration& cal, const Actor& a, const SE2& ego) {
  std::vector<Pixel> out;
  for (Vec2 c : a.footprint.corners()) {
    Vec2 local = ego.to_local(c);
    for (double z : {0.0, a.height}) out.push_back(project(cal, local.x, local.y, z));
  }
  return out;
}

bool same_pixel(const Image& a, const Image& b, int x, int y) {
  return std::equal(a.at(x, y), a.at(x, y) + 3, b.at(x, y));
}

class CameraTest : public ::testing::Test {
 protected:
  void SetUp() override {
    map_ = straight_road();
    world_ = build_sensor_world(*map_, {/*scenery=*/false});
    config_.width = 320, config_.height = 180;
    base_ = snapshot_at_origin();
  }
  Image render(const WorldSnapshot& s, uint64_t seed = 1) const {
    return render_camera(*world_, s, config_, photometry_, seed);
  }

  std::unique_ptr<Map> map_;
  std::shared_ptr<const SensorWorld> world_;
  CameraConfig config_;
  Photometry photometry_ = clean_photometry();
  WorldSnapshot base_;
};

TEST_F(CameraTest, VehicleFillsExactlyItsProjectedBox) {
  WorldSnapshot with = base_;
  Actor car = actor(AgentClass::vehicle, 14, 2.0, 0.3, 4.6, 1.9, 1.6);
  with.actors.push_back(car);
  Image empty = render(base_), image = render(with);
  std::vector<Pixel> h = hull(projected_corners(camera_calibration(config_), car, base_.ego.pose));
  int inside = 0, outside = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      double d = inside_distance(h, x, y);
      if (d > 1.5) {
        ++inside;
        EXPECT_FALSE(same_pixel(image, empty, x, y)) << "background inside the box at " << x << "," << y;
      } else if (d < -1.5) {
        ++outside;
        EXPECT_TRUE(same_pixel(image, empty, x, y)) << "box drawn outside its projection at " << x << "," << y;
      }
    }
  EXPECT_GT(inside, 300);
  EXPECT_GT(outside, 40000);
}

TEST_F(CameraTest, BoxStraightAheadIsCentredAndBoxBehindIsInvisible) {
  WorldSnapshot ahead = base_, behind = base_;
  ahead.actors.push_back(actor(AgentClass::generic_object, 25, 0, 0, 2, 2, 2));
  behind.actors.push_back(actor(AgentClass::vehicle, -8, 0, 0, 4.5, 1.9, 1.6));
  Image empty = render(base_), front = render(ahead), back = render(behind);
  double sum = 0;
  int n = 0;
  for (int y = 0; y < front.height; ++y)
    for (int x = 0; x < front.width; ++x)
      if (!same_pixel(front, empty, x, y)) sum += x, ++n;
  ASSERT_GT(n, 50);
  // The optical axis projects to u = cx = W/2, the box's centre column.
  EXPECT_NEAR(sum / n, config_.width / 2.0, 0.6);
  EXPECT_EQ(back.pixels, empty.pixels);
}

// "Sky" is bright and clearly blue; the road, white paint, grass and the hazy far ground are not.
bool is_sky(const uint8_t* p) { return p[2] > 150 && p[2] > p[0] + 15; }

TEST_F(CameraTest, SkyLiesAboveTheHorizonRowOfAPitchedCamera) {
  for (double pitch : {0.0, 6.0, -4.0}) {
    config_.pitch_deg = pitch;
    Image image = render(base_);
    // A horizontal ray far away projects to v = cy - fy tan(pitch) (pitch down moves it up).
    double fy = (config_.width / 2.0) / std::tan(config_.hfov_deg * kDeg / 2);
    double horizon = config_.height / 2.0 - fy * std::tan(pitch * kDeg);
    for (int y = 0; y < image.height; ++y) {
      if (std::abs(y - horizon) < 2) continue;
      for (int x = 0; x < image.width; x += 7)
        ASSERT_EQ(is_sky(image.at(x, y)), y < horizon) << "pitch " << pitch << " row " << y << " col " << x;
    }
  }
}

TEST_F(CameraTest, NearerBoxOccludesFartherOneWhateverTheOrder) {
  Actor near_box = actor(AgentClass::vehicle, 12, 0, 0, 4.5, 1.9, 1.5, "near");
  Actor far_box = actor(AgentClass::generic_object, 30, 0, 0, 2, 8, 4, "far");
  WorldSnapshot both = base_, reversed = base_, only_near = base_, only_far = base_;
  both.actors = {near_box, far_box};
  reversed.actors = {far_box, near_box};
  only_near.actors = {near_box};
  only_far.actors = {far_box};
  Image a = render(both), b = render(reversed), n = render(only_near), f = render(only_far);
  EXPECT_EQ(a.pixels, b.pixels);
  CameraCalibration cal = camera_calibration(config_);
  // Centre of the near box's front face: the near box wins.
  Pixel c = project(cal, 12 - 2.25, 0, 0.75);
  int cx = int(std::lround(c.u)), cy = int(std::lround(c.v));
  EXPECT_TRUE(same_pixel(a, n, cx, cy));
  EXPECT_FALSE(same_pixel(a, f, cx, cy));
  // Above the near box, the far box is visible.
  Pixel top = project(cal, 30 - 1, 0, 3.5);
  int tx = int(std::lround(top.u)), ty = int(std::lround(top.v));
  EXPECT_TRUE(same_pixel(a, f, tx, ty));
  EXPECT_FALSE(same_pixel(a, n, tx, ty));
}

TEST_F(CameraTest, SameSeedSameImageOtherSeedOtherNoise) {
  photometry_.noise_std = 0.02;
  WorldSnapshot s = base_;
  s.actors.push_back(actor(AgentClass::pedestrian, 9, 3, 0, 0.6, 0.6, 1.75));
  Image a = render(s, 7), b = render(s, 7), c = render(s, 8);
  EXPECT_EQ(a.pixels, b.pixels);
  EXPECT_NE(a.pixels, c.pixels);
  // The noise has the configured spread: 0.02 of full scale ≈ 5.1 levels.
  photometry_.noise_std = 0;
  Image clean = render(s, 7);
  double sum = 0, sum2 = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i) {
    double d = double(a.pixels[i]) - clean.pixels[i];
    sum += d, sum2 += d * d;
  }
  double n = a.pixels.size();
  EXPECT_NEAR(sum / n, 0, 0.3);
  EXPECT_NEAR(std::sqrt(sum2 / n - (sum / n) * (sum / n)), 5.1, 0.6);  // clipping at 0/255 trims a little
}

TEST_F(CameraTest, PhotometryExposureScalesTheImage) {
  Image normal = render(base_);
  photometry_.exposure = 0.5;
  Image dark = render(base_);
  double ratio_sum = 0;
  int n = 0;
  for (size_t i = 0; i < normal.pixels.size(); ++i)
    if (normal.pixels[i] > 40 && normal.pixels[i] < 250) ratio_sum += double(dark.pixels[i]) / normal.pixels[i], ++n;
  ASSERT_GT(n, 1000);
  EXPECT_NEAR(ratio_sum / n, 0.5, 0.02);
}

TEST_F(CameraTest, SupersamplingKeepsTheGeometry) {
  WorldSnapshot s = base_;
  Actor car = actor(AgentClass::generic_object, 15, -1, 0.2, 4, 2, 2);
  s.actors.push_back(car);
  config_.supersample = 3;
  Image fine = render(s), empty = render(base_);
  std::vector<Pixel> h = hull(projected_corners(camera_calibration(config_), car, base_.ego.pose));
  for (int y = 0; y < fine.height; ++y)
    for (int x = 0; x < fine.width; ++x) {
      double d = inside_distance(h, x, y);
      if (d > 1.5) {
        EXPECT_FALSE(same_pixel(fine, empty, x, y));
      } else if (d < -1.5) {
        EXPECT_TRUE(same_pixel(fine, empty, x, y));
      }
    }
}

// A signalised connector leaving the ego's lane at x = 30: its head shows the snapshot's state.
TEST(CameraSignals, HeadShowsTheConnectorState) {
  auto map = straight_road();
  Lane lane;
  lane.id = 100, lane.roadblock_id = 1;
  lane.baseline = Polyline({{kX0 - 200, kY0 - 1.75}, {kX0 + 30, kY0 - 1.75}});
  lane.polygon = rect(-200, -3.5, 30, 0);
  map->lanes.push_back(lane);
  map->roadblocks[0].lane_ids = {100};
  LaneConnector c;
  c.id = 200, c.exit_lane = 100, c.has_traffic_light = true;
  c.baseline = Polyline({{kX0 + 30, kY0 - 1.75}, {kX0 + 50, kY0 - 1.75}});
  map->lane_connectors.push_back(c);
  auto world = build_sensor_world(*map, {false});
  ASSERT_EQ(world->signal_heads.size(), 1u);
  const auto& head = world->signal_heads[0];
  EXPECT_EQ(head.lane_connector_id, 200);
  EXPECT_NEAR(std::cos(head.facing), -1, 1e-9);  // faces the approaching ego
  EXPECT_GT(head.center.x - kX0, 30);            // beyond the stop point

  CameraConfig config;
  config.width = 640, config.height = 360;
  WorldSnapshot s = snapshot_at_origin();
  s.ego.pose = SE2(kX0 + 20, kY0 - 1.75, 0);  // 31 m before the head
  CameraCalibration cal = camera_calibration(config);
  auto lamp_pixel = [&](double dz) {
    Vec2 local = s.ego.pose.to_local({head.center.x, head.center.y});
    Pixel p = project(cal, local.x - 0.17, local.y, head.center.z + dz);  // lamp face
    return std::pair<int, int>(int(std::lround(p.u)), int(std::lround(p.v)));
  };
  auto [rx, ry] = lamp_pixel(0.36);   // red lamp on top (0.36 m lamp spacing)
  auto [gx, gy] = lamp_pixel(-0.36);  // green at the bottom
  for (TrafficLightState state : {TrafficLightState::red, TrafficLightState::green}) {
    s.traffic_lights = {{200, state}};
    Image image = render_camera(*world, s, config, clean_photometry(), 1);
    const uint8_t *red = image.at(rx, ry), *green = image.at(gx, gy);
    bool red_lit = red[0] > 180 && red[1] < 100, green_lit = green[1] > 180 && green[0] < 120;
    EXPECT_EQ(red_lit, state == TrafficLightState::red);
    EXPECT_EQ(green_lit, state == TrafficLightState::green);
  }
}

// ---------------------------------------------------------------------------------------------
// LiDAR

TEST(LidarBeams, DefaultLayoutIsDenseNearTheHorizon) {
  LidarConfig c;
  std::vector<double> e = lidar_beam_elevations(c);
  ASSERT_EQ(e.size(), 32u);
  EXPECT_NEAR(e.front(), 10 * kDeg, 1e-12);
  EXPECT_NEAR(e.back(), -30 * kDeg, 1e-12);
  for (size_t i = 1; i < e.size(); ++i) EXPECT_LT(e[i], e[i - 1]);
  auto in_band = [](double x) { return x <= 2 * kDeg + 1e-12 && x >= -4 * kDeg - 1e-12; };
  int dense = std::count_if(e.begin(), e.end(), in_band);
  EXPECT_EQ(dense, 20);
}

LidarConfig simple_lidar(int beams, double up, double down, int steps) {
  LidarConfig c;
  c.beams = beams, c.dense_beams = 0, c.elevation_up_deg = up, c.elevation_down_deg = down;
  c.azimuth_steps = steps, c.dropout = 0;
  return c;
}

TEST(LidarBeams, UniformLayoutWithoutDenseBand) {
  std::vector<double> e = lidar_beam_elevations(simple_lidar(5, -5, -25, 8));
  std::vector<double> expected{-5, -10, -15, -20, -25};
  ASSERT_EQ(e.size(), 5u);
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(e[i], expected[i] * kDeg, 1e-12);
}

struct CloudPoint {
  double x, y, z, intensity;
  double range() const { return std::sqrt(x * x + y * y + z * z); }
  double elevation() const { return std::atan2(z, std::hypot(x, y)); }
  double azimuth() const { return std::atan2(y, x); }
};

std::vector<CloudPoint> points(const LidarPointCloud& c) {
  std::vector<CloudPoint> out;
  for (size_t i = 0; i < c.size(); ++i)
    out.push_back({c.points[4 * i], c.points[4 * i + 1], c.points[4 * i + 2], c.points[4 * i + 3]});
  return out;
}

TEST(Lidar, FlatGroundRangesAndCount) {
  Map empty;
  auto world = build_sensor_world(empty);
  WorldSnapshot s = snapshot_at_origin();  // far outside the (empty) map: bare ground
  LidarConfig c = simple_lidar(5, -5, -25, 90);
  LidarPointCloud cloud = cast_lidar(*world, s, c, 3);
  // Every beam points down and meets flat ground within 80 m (the farthest at 1.9 / sin 5° = 21.8 m).
  ASSERT_EQ(cloud.size(), 5u * 90);
  EXPECT_EQ(cloud.lidar2ego_translation, (std::array<double, 3>{1.5, 0.0, 1.9}));
  const double h = 1.9, sigma = c.range_noise_m;
  for (const CloudPoint& p : points(cloud)) {
    double beam = std::round(p.elevation() / kDeg / 5) * 5;  // nearest of -5, -10, ... -25
    ASSERT_GE(beam, -25);
    ASSERT_LE(beam, -5);
    EXPECT_NEAR(p.elevation(), beam * kDeg, 1e-5);
    EXPECT_NEAR(p.range(), h / std::sin(-beam * kDeg), 5 * sigma);
    EXPECT_NEAR(p.z, -h, 5 * sigma);
  }
}

TEST(Lidar, NothingBeyondMaxRange) {
  Map empty;
  auto world = build_sensor_world(empty);
  // +2 ... -3 degrees: only -2° (54.4 m) and -3° (36.3 m) meet the ground within 80 m;
  // -1° would at 1.9 / sin 1° = 108.9 m.
  LidarConfig c = simple_lidar(6, 2, -3, 100);
  LidarPointCloud cloud = cast_lidar(*world, snapshot_at_origin(), c, 3);
  EXPECT_EQ(cloud.size(), 2u * 100);
  for (const CloudPoint& p : points(cloud)) EXPECT_LE(p.range(), c.max_range_m + 5 * c.range_noise_m);
}

TEST(Lidar, WallStraightAheadAtKnownDistance) {
  Map empty;
  auto world = build_sensor_world(empty);
  WorldSnapshot s = snapshot_at_origin();
  const double d = 20;  // from the sensor (x = 1.5) to the wall's face
  s.actors.push_back(actor(AgentClass::generic_object, 1.5 + d + 1, 0, 0, 2, 40, 6));
  LidarConfig c = simple_lidar(9, 20, -20, 360);
  auto cloud = points(cast_lidar(*world, s, c, 5));
  int on_wall = 0;
  for (const CloudPoint& p : cloud) {
    if (std::abs(p.azimuth()) > 2.5 * kDeg || p.z < -1.85) continue;  // skip ground returns
    // The plane x = d: noise runs along the ray, so x deviates by at most the range noise.
    EXPECT_NEAR(p.x, d, 5 * c.range_noise_m);
    EXPECT_NEAR(p.range(), d / (std::cos(p.elevation()) * std::cos(p.azimuth())), 5 * c.range_noise_m);
    ++on_wall;
  }
  // Beams +10°, +5°, 0°, -5° meet the wall (at +15° the ray passes 1.9 + 20 tan 15° = 7.4 m > 6 m
  // high; at -10° the ground comes first, at 1.9 / tan 10° = 10.8 m), each in the 5 columns
  // -2°..+2° (1° steps).
  EXPECT_EQ(on_wall, 4 * 5);
}

TEST(Lidar, CarFortyMetresAheadGetsSeveralPoints) {
  auto map = straight_road();
  auto world = build_sensor_world(*map);
  WorldSnapshot s = snapshot_at_origin();
  s.actors.push_back(actor(AgentClass::vehicle, 1.5 + 40 + 2.25, 0, 0, 4.5, 1.8, 1.5));
  LidarConfig c;  // the default sensor
  auto cloud = cast_lidar(*world, s, c, 5);
  int hits = 0;
  for (const CloudPoint& p : points(cloud))
    if (p.x > 39.9 && p.x < 44.6 && std::abs(p.y) < 1.0 && p.z > -1.8) ++hits;
  EXPECT_GE(hits, 10);
  // The whole sweep stays within the budget of the occupancy targets.
  EXPECT_GT(cloud.size(), 5000u);
  EXPECT_LT(cloud.size(), 15000u);
}

TEST(Lidar, RaisedWalkwayAndBrightMarkings) {
  auto map = std::make_unique<Map>();
  map->name = "walk";
  MapArea walk;
  walk.id = 1;
  walk.polygon = rect(-30, 5, 30, 9);
  map->walkways.push_back(walk);
  Roadblock rb;
  rb.id = 2;
  rb.polygon = rect(-30, -3.5, 30, 5);
  map->roadblocks.push_back(rb);
  map->boundaries.push_back({3, BoundaryType::lane_solid, Polyline({{kX0 - 30, kY0 + 2}, {kX0 + 30, kY0 + 2}})});
  auto world = build_sensor_world(*map, {false});
  LidarConfig c = simple_lidar(6, -8, -33, 2048);
  auto cloud = points(cast_lidar(*world, snapshot_at_origin(), c, 9));
  int on_walk = 0, on_line = 0, on_road = 0;
  double line_intensity = 0, road_intensity = 0;
  for (const CloudPoint& p : cloud) {
    double y = p.y, x = p.x + 1.5;  // ego frame
    if (y > 5.3 && y < 8.7 && std::abs(x) < 25) {
      EXPECT_NEAR(p.z, -1.9 + 0.15, 5 * c.range_noise_m) << x << "," << y;
      ++on_walk;
    } else if (y < 4.7 && y > -3.2 && std::abs(x) < 25) {
      EXPECT_NEAR(p.z, -1.9, 5 * c.range_noise_m);
      if (std::abs(y - 2) < 0.04) line_intensity += p.intensity, ++on_line;
      if (std::abs(y - 2) > 0.3) road_intensity += p.intensity, ++on_road;
    }
  }
  EXPECT_GT(on_walk, 100);
  ASSERT_GT(on_line, 5);
  ASSERT_GT(on_road, 100);
  EXPECT_GT(line_intensity / on_line, 3 * road_intensity / on_road);
}

TEST(Lidar, DeterministicPerSeedAndDropout) {
  Map empty;
  auto world = build_sensor_world(empty);
  LidarConfig c = simple_lidar(5, -5, -25, 90);
  WorldSnapshot s = snapshot_at_origin();
  auto a = cast_lidar(*world, s, c, 11), b = cast_lidar(*world, s, c, 11), other = cast_lidar(*world, s, c, 12);
  EXPECT_EQ(a.points, b.points);
  EXPECT_NE(a.points, other.points);
  c.dropout = 0.5;
  size_t kept = cast_lidar(*world, s, c, 11).size();
  EXPECT_NEAR(double(kept), 225, 45);  // binomial(450, 0.5): sd 10.6
}

// ---------------------------------------------------------------------------------------------
// Configuration and capture

SensorConfig parse(const std::string& text) {
  ConfigReader r(nlohmann::json::parse(text), "sensors.json");
  SensorConfig c;
  read_config(r, c);
  return c;
}

std::string error_of(const std::string& text) {
  try {
    parse(text);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(SensorConfig, ReadsCamerasAndLidar) {
  SensorConfig c = parse(R"({"cameras": [{"name": "cam_f0", "width": 640, "height": 360},
                                         {"name": "cam_l0", "pitch_deg": 3}],
                             "lidar": {"beams": 32, "dense_beams": 16, "azimuth_steps": 1024}})");
  ASSERT_EQ(c.cameras.size(), 2u);
  EXPECT_EQ(c.cameras[0].width, 640);
  EXPECT_EQ(c.cameras[1].name, "cam_l0");
  EXPECT_EQ(c.cameras[1].yaw_deg, 55);  // the rig's mounting unless overridden
  EXPECT_EQ(c.cameras[1].pitch_deg, 3);
  EXPECT_TRUE(c.lidar);
  EXPECT_EQ(c.lidar_config.beams, 32);
  EXPECT_EQ(c.lidar_config.azimuth_steps, 1024);
  EXPECT_FALSE(parse(R"({"lidar": false})").lidar);
  SensorConfig defaults = parse("{}");
  ASSERT_EQ(defaults.cameras.size(), 1u);
  EXPECT_EQ(defaults.cameras[0].name, "cam_f0");
}

TEST(SensorConfig, RejectsBadFieldsByName) {
  EXPECT_NE(error_of(R"({"cameras": [{"name": "cam_f0", "focal": 3}]})").find("focal"), std::string::npos);
  EXPECT_NE(error_of(R"({"lidar": {"beamz": 3}})").find("beamz"), std::string::npos);
  EXPECT_NE(error_of(R"({"radar": true})").find("radar"), std::string::npos);
  EXPECT_NE(error_of(R"({"cameras": [{"name": "cam_f0", "hfov_deg": 200}]})").find("hfov_deg"), std::string::npos);
  EXPECT_NE(error_of(R"({"cameras": [{"name": "front"}]})").find("front"), std::string::npos);
  EXPECT_NE(error_of(R"({"cameras": [{"name": "cam_f0"}, {"name": "cam_f0"}]})").find("twice"), std::string::npos);
  EXPECT_NE(error_of(R"({"lidar": "yes"})").find("lidar"), std::string::npos);
  EXPECT_NE(error_of(R"({"lidar": {"beams": 0}})").find("beams"), std::string::npos);
  EXPECT_NE(error_of(R"({"lidar": {"dense_up_deg": 20}})").find("dense band"), std::string::npos);
}

TEST(SensorCapture, RunsWhatIsConfigured) {
  auto map = straight_road();
  auto world = build_sensor_world(*map);
  SensorConfig c;
  c.cameras = {navsim_camera("cam_f0", 96, 54), navsim_camera("cam_b0", 96, 54)};
  WorldSnapshot s = snapshot_at_origin();
  SensorData data = capture_sensors(*world, s, c, Photometry{}, 4);
  ASSERT_EQ(data.cameras.size(), 2u);
  EXPECT_EQ(data.cameras[1].name, "cam_b0");
  EXPECT_EQ(data.cameras[1].image.width, 96);
  EXPECT_EQ(data.cameras[1].calibration.sensor2ego_rotation, camera_calibration(c.cameras[1]).sensor2ego_rotation);
  ASSERT_TRUE(data.lidar.has_value());
  EXPECT_GT(data.lidar->size(), 1000u);
  c.lidar = false;
  EXPECT_FALSE(capture_sensors(*world, s, c, Photometry{}, 4).lidar.has_value());
  // Same seed, same data.
  SensorData again = capture_sensors(*world, s, c, Photometry{}, 4);
  EXPECT_EQ(again.cameras[0].image.pixels, data.cameras[0].image.pixels);
}

TEST(SensorInput, NonFiniteInputIsAnErrorNamingIt) {
  auto map = straight_road();
  map->walkways.push_back({77, {{kX0, kY0 + 5}, {kX0 + 10, kY0 + 5}, {kX0 + 10, std::nan("")}}});
  try {
    build_sensor_world(*map);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("walkway 77"), std::string::npos) << e.what();
  }
  Map empty;
  auto world = build_sensor_world(empty);
  WorldSnapshot s = snapshot_at_origin();
  s.actors.push_back(actor(AgentClass::vehicle, 10, 0, std::nan(""), 4, 2, 1.5, "ghost"));
  EXPECT_THROW(cast_lidar(*world, s, LidarConfig{}, 1), Error);
  try {
    render_camera(*world, s, CameraConfig{}, Photometry{}, 1);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("ghost"), std::string::npos) << e.what();
  }
  EXPECT_NE(error_of(R"({"cameras": [{"name": "cam_f0", "width": 8000, "height": 8000}]})").find("too many"),
            std::string::npos);
}

TEST(Photometry, RandomIsSeededAndInRange) {
  Rng a(5), b(5);
  Photometry p = random_photometry(a), q = random_photometry(b);
  EXPECT_EQ(p.sun_elevation_deg, q.sun_elevation_deg);
  EXPECT_EQ(p.exposure, q.exposure);
  for (int i = 0; i < 50; ++i) {
    Photometry r = random_photometry(a);
    EXPECT_GE(r.sun_elevation_deg, 8);
    EXPECT_LE(r.sun_elevation_deg, 70);
    EXPECT_GT(r.exposure, 0.7);
    EXPECT_LT(r.exposure, 1.2);
  }
}

}  // namespace
}  // namespace sgdrive
