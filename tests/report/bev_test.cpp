#include "report/bev.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "report/draw.h"

namespace sgdrive {
namespace {

// The current ego stands at a world pose facing north, so the figure must rotate the map.
const SE2 kEgo(100, 50, M_PI / 2);
constexpr double kSpeed = 5;  // m/s, straight ahead

uint32_t rgb_at(const Image& image, int x, int y) {
  const uint8_t* p = image.at(x, y);
  return uint32_t(p[0]) << 16 | uint32_t(p[1]) << 8 | p[2];
}

// An axis-aligned rectangle given in the current ego frame, as a world ring.
Ring ego_rect(double x0, double x1, double y0, double y1) {
  return {kEgo.apply({x0, y0}), kEgo.apply({x1, y0}), kEgo.apply({x1, y1}), kEgo.apply({x0, y1})};
}

Polyline ego_line(Vec2 a, Vec2 b) { return Polyline({kEgo.apply(a), kEgo.apply(b)}); }

// Ego frame (up to +x ahead, y left): lane 1 (route, roadblock 10) at y in [-1.75, 1.75] from
// x = -60 to 20, the oncoming lane 2 (roadblock 20) at y in [1.75, 5.25], then lane connector
// 100 (red light) from x = 20 to 40 into lane 3; a walkway left of the road.
std::shared_ptr<Map> test_map() {
  auto map = std::make_shared<Map>();
  Lane l1;
  l1.id = 1, l1.roadblock_id = 10, l1.baseline = ego_line({-60, 0}, {20, 0});
  l1.polygon = ego_rect(-60, 20, -1.75, 1.75);
  l1.successors = {100};
  Lane l2;
  l2.id = 2, l2.roadblock_id = 20, l2.baseline = ego_line({20, 3.5}, {-60, 3.5});
  l2.polygon = ego_rect(-60, 20, 1.75, 5.25);
  Lane l3;
  l3.id = 3, l3.roadblock_id = 11, l3.baseline = ego_line({40, 0}, {80, 0}), l3.polygon = ego_rect(40, 80, -1.75, 1.75);
  map->lanes = {l1, l2, l3};
  LaneConnector c;
  c.id = 100, c.roadblock_connector_id = 200, c.exit_lane = 1, c.entry_lane = 3;
  c.baseline = ego_line({20, 0}, {40, 0}), c.polygon = ego_rect(20, 40, -1.75, 1.75), c.has_traffic_light = true;
  map->lane_connectors = {c};
  Roadblock r10, r20, r11;
  r10.id = 10, r10.polygon = l1.polygon, r10.lane_ids = {1};
  r20.id = 20, r20.polygon = l2.polygon, r20.lane_ids = {2};
  r11.id = 11, r11.polygon = l3.polygon, r11.lane_ids = {3};
  map->roadblocks = {r10, r20, r11};
  RoadblockConnector rc;
  rc.id = 200, rc.polygon = c.polygon, rc.lane_connector_ids = {100}, rc.from_roadblock = 10, rc.to_roadblock = 11;
  map->roadblock_connectors = {rc};
  map->walkways = {{1, ego_rect(-60, 20, 5.25, 9)}};
  map->crosswalks = {{1, ego_rect(16, 19, -1.75, 5.25)}};
  map->stop_lines = {{1, StopLineType::traffic_light, ego_rect(19.5, 20, -1.75, 1.75)}};
  map->boundaries = {{1, BoundaryType::road_edge, ego_line({-60, -1.75}, {20, -1.75})},
                     {2, BoundaryType::center_double, ego_line({-60, 1.75}, {20, 1.75})},
                     {3, BoundaryType::road_edge, ego_line({-60, 5.25}, {20, 5.25})}};
  map->finalize();
  return map;
}

Annotation box(AgentClass cls, double x, double y, double length, double width, Vec2 velocity) {
  Annotation a;
  a.cls = cls;
  a.box = {x, y, 0, length, width, 1.5, 0};
  a.velocity = velocity;
  return a;
}

// 14 frames driving straight at kSpeed; frame 3 (current) holds the agents and the red light.
Scene test_scene() {
  Scene scene;
  scene.metadata = {"0123456789abcdef", "synthetic-log", "test-town", "test", 0};
  scene.map = test_map();
  for (int k = 0; k < Scene::kNumFrames; ++k) {
    Frame f;
    f.token = k == Scene::kCurrentFrame ? "0123456789abcdef" : "frame" + std::to_string(k);
    double s = kSpeed * 0.5 * (k - Scene::kCurrentFrame);
    f.ego.pose = SE2(kEgo.apply({s, 0}), kEgo.heading);
    f.ego.velocity = {kSpeed, 0};
    f.command = DrivingCommand::forward;
    scene.frames.push_back(f);
  }
  Frame& now = scene.frames[Scene::kCurrentFrame];
  now.annotations = {box(AgentClass::vehicle, 10, 0, 4.8, 2.0, {3, 0}),
                     box(AgentClass::pedestrian, 0, 5, 0.8, 0.8, {0, 0})};
  now.traffic_lights = {{100, TrafficLightState::red}};
  now.roadblock_ids = {10, 200, 11};
  return scene;
}

// Pixel holding the ego-frame point (x, y), by hand: up is +x, left is +y, range_m to each edge.
struct Pixel {
  int x, y;
};
Pixel pixel_of(double x, double y, const BevOptions& o = {}) {
  double px_per_m = o.size_px / (2 * o.range_m);
  return {int(std::floor(o.size_px / 2.0 - y * px_per_m)), int(std::floor(o.size_px / 2.0 - x * px_per_m))};
}
uint32_t rgb_at_ego(const Image& image, double x, double y, const BevOptions& o = {}) {
  Pixel p = pixel_of(x, y, o);
  return rgb_at(image, p.x, p.y);
}

class BevTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = new Scene(test_scene());
    bev_ = new Image(render_bev(*scene_));
  }
  static void TearDownTestSuite() {
    delete bev_;
    delete scene_;
  }
  static Scene* scene_;
  static Image* bev_;
};
Scene* BevTest::scene_ = nullptr;
Image* BevTest::bev_ = nullptr;

TEST_F(BevTest, ImageHasTheConfiguredSize) {
  EXPECT_EQ(bev_->width, 640);
  EXPECT_EQ(bev_->height, 640);
  EXPECT_EQ(bev_->channels, 3);
  EXPECT_EQ(bev_->pixels.size(), 640u * 640u * 3u);
  Image small = render_bev(*scene_, {25, 200});
  EXPECT_EQ(small.width, 200);
  EXPECT_EQ(small.height, 200);
}

TEST_F(BevTest, VehicleAheadIsAboveTheCentre) {
  // Inside the 4.8 x 2 m box centred 10 m ahead, 0.5 m off its heading tick and the ego future.
  EXPECT_EQ(rgb_at_ego(*bev_, 9, 0.5), bev_color::agent(AgentClass::vehicle));
  EXPECT_EQ(rgb_at_ego(*bev_, 11, -0.5), bev_color::agent(AgentClass::vehicle));
  Pixel p = pixel_of(9, 0.5);
  EXPECT_EQ(p.x, 316);  // 320 - 0.5 m * 8 px/m
  EXPECT_EQ(p.y, 248);  // 320 - 9 m * 8 px/m
  // Mirrored behind the ego there is only road (the route).
  EXPECT_EQ(rgb_at_ego(*bev_, -9, 0.5), bev_color::route);
}

TEST_F(BevTest, PedestrianLandsLeftOfTheCentre) {
  uint32_t colour = bev_color::agent(AgentClass::pedestrian);
  double sum_x = 0, sum_y = 0;
  int count = 0;
  // Within 15 m of the ego (120 px), away from the legend's swatches.
  for (int y = 200; y < 440; ++y)
    for (int x = 200; x < 440; ++x)
      if (rgb_at(*bev_, x, y) == colour) sum_x += x + 0.5, sum_y += y + 0.5, ++count;
  ASSERT_GT(count, 10);  // a 0.8 m square is 6.4 px wide
  EXPECT_NEAR(sum_x / count, 320 - 5 * 8, 2.0);
  EXPECT_NEAR(sum_y / count, 320, 2.0);
}

TEST_F(BevTest, LegendCanBeTurnedOff) {
  auto count_colour = [](const Image& image, uint32_t colour) {
    int n = 0;
    for (int y = 0; y < image.height; ++y)
      for (int x = 0; x < image.width; ++x) n += rgb_at(image, x, y) == colour;
    return n;
  };
  BevOptions plain;
  plain.legend = false;
  Image image = render_bev(*scene_, plain);
  // Without the legend's swatch the pedestrian colour is the pedestrian alone: a 0.8 m square
  // at 8 px per metre, 6.4 x 6.4 px less its outline.
  uint32_t colour = bev_color::agent(AgentClass::pedestrian);
  EXPECT_GT(count_colour(image, colour), 9);
  EXPECT_LE(count_colour(image, colour), 49);
  EXPECT_GT(count_colour(*bev_, colour), count_colour(image, colour));
}

TEST_F(BevTest, EgoFootprintAtTheCentre) {
  // The footprint's centre is 1.461 m ahead of the rear axle; 0.6 m aside of the future path.
  EXPECT_EQ(rgb_at_ego(*bev_, 1.461, 0.6), bev_color::ego);
  EXPECT_EQ(rgb_at_ego(*bev_, 3.5, -0.8), bev_color::ego);   // near the front bumper (4.049 m)
  EXPECT_EQ(rgb_at_ego(*bev_, -0.9, 0.8), bev_color::ego);   // near the rear bumper (-1.127 m)
  EXPECT_NE(rgb_at_ego(*bev_, 1.461, 1.5), bev_color::ego);  // beyond the half width (1.15 m)
}

TEST_F(BevTest, MapLayersHaveTheirColours) {
  EXPECT_EQ(rgb_at_ego(*bev_, 0, -30), bev_color::background);  // off the map
  EXPECT_EQ(rgb_at_ego(*bev_, -20, 3.0), bev_color::drivable);   // oncoming lane, off route
  EXPECT_EQ(rgb_at_ego(*bev_, -20, -1.0), bev_color::route);     // ego lane, on the route
  EXPECT_EQ(rgb_at_ego(*bev_, -20, 7.0), bev_color::walkway);
  EXPECT_EQ(rgb_at_ego(*bev_, 30, -1.0), bev_color::route);      // connector on the route
}

TEST_F(BevTest, RedLightAtTheStartOfItsConnector) {
  EXPECT_EQ(rgb_at_ego(*bev_, 22, 0.3), bev_color::traffic_light(TrafficLightState::red));
  EXPECT_NE(rgb_at_ego(*bev_, 30, 0.3), bev_color::traffic_light(TrafficLightState::red));  // past 4 m
}

TEST_F(BevTest, ExtraTrajectoryIsDrawnWithItsColour) {
  BevTrajectory t;
  t.label = "prediction";
  t.rgb = 0x9467bd;
  for (int k = 1; k <= 8; ++k) t.trajectory.poses.push_back(SE2(3 * k, -10, 0));
  Image image = render_bev(*scene_, {}, {t});
  EXPECT_EQ(rgb_at_ego(image, 12, -10), t.rgb);   // a pose's dot
  EXPECT_NE(rgb_at_ego(*bev_, 12, -10), t.rgb);
}

TEST_F(BevTest, RenderingIsDeterministic) {
  Image again = render_bev(test_scene());
  EXPECT_EQ(again.pixels, bev_->pixels);
}

TEST_F(BevTest, FollowsTheViewRange) {
  BevOptions wide{80, 640};  // 4 px per metre: the vehicle 10 m ahead is 40 px above the centre
  Image image = render_bev(*scene_, wide);
  EXPECT_EQ(rgb_at_ego(image, 9, 0.6, wide), bev_color::agent(AgentClass::vehicle));
  EXPECT_EQ(pixel_of(9, 0.6, wide).y, 284);
}

TEST_F(BevTest, SceneFigureShowsTheCameraOnTheRight) {
  // 64 x 36 camera in four flat quadrants.
  const uint32_t quadrant[2][2] = {{0x10c020, 0x2040e0}, {0xe02040, 0xf0f000}};  // [row][column]
  Image camera(64, 36, 3);
  for (int y = 0; y < 36; ++y)
    for (int x = 0; x < 64; ++x) {
      uint32_t c = quadrant[y / 18][x / 32];
      uint8_t* p = camera.at(x, y);
      p[0] = c >> 16, p[1] = (c >> 8) & 0xff, p[2] = c & 0xff;
    }
  Scene scene = test_scene();
  scene.frames[Scene::kCurrentFrame].sensors.cameras.push_back({"cam_f0", {}, camera, {}});
  Image figure = render_scene_figure(scene);
  Image bev_only = render_scene_figure(*scene_);

  double scale = 640.0 / 36;  // the camera is scaled to the BEV's height
  EXPECT_EQ(bev_only.width, 640);
  EXPECT_GT(bev_only.height, 640);  // a title line above
  EXPECT_GE(figure.width, 640 + int(64 * scale));
  EXPECT_EQ(figure.height, bev_only.height);
  // Quadrant centres, measured from the bottom-right corner the camera is aligned to.
  for (int row = 0; row < 2; ++row)
    for (int col = 0; col < 2; ++col) {
      int x = figure.width - int((64 - (16 + 32 * col)) * scale);
      int y = figure.height - int((36 - (9 + 18 * row)) * scale);
      EXPECT_EQ(rgb_at(figure, x, y), quadrant[row][col]) << row << " " << col;
    }
  // The BEV on the left, under the title.
  int title = figure.height - 640;
  Pixel p = pixel_of(9, 0.5);
  EXPECT_EQ(rgb_at(figure, p.x, p.y + title), bev_color::agent(AgentClass::vehicle));
}

TEST(SceneFigure, AcceptsGrayCamerasAndRejectsOddChannelCounts) {
  Scene scene = test_scene();
  Image gray(32, 18, 1);
  std::fill(gray.pixels.begin(), gray.pixels.end(), 200);
  scene.frames[Scene::kCurrentFrame].sensors.cameras.push_back({"cam_f0", {}, gray, {}});
  Image figure = render_scene_figure(scene);
  EXPECT_EQ(rgb_at(figure, figure.width - 10, figure.height - 10), 0xc8c8c8u);

  scene.frames[Scene::kCurrentFrame].sensors.cameras[0].image = Image(32, 18, 2);
  EXPECT_THROW(render_scene_figure(scene), Error);
}

TEST(Canvas, ConvertsCairoPixelsToRgb) {
  Canvas canvas(3, 2, 0x123456);
  Image image = canvas.to_image();
  ASSERT_EQ(image.width, 3);
  ASSERT_EQ(image.height, 2);
  EXPECT_EQ(image.at(2, 1)[0], 0x12);
  EXPECT_EQ(image.at(2, 1)[1], 0x34);
  EXPECT_EQ(image.at(2, 1)[2], 0x56);

  Image source(2, 2, 3);
  for (size_t i = 0; i < source.pixels.size(); ++i) source.pixels[i] = uint8_t(20 * i + 7);
  Canvas copy(2, 2, 0x000000);
  paint_image(copy.cr(), source, 0, 0, 1);
  EXPECT_EQ(copy.to_image().pixels, source.pixels);
}

TEST(Canvas, MixesColours) {
  EXPECT_EQ(mix_colors(0x000000, 0xffffff, 0.5), 0x808080u);
  EXPECT_EQ(mix_colors(0x204060, 0x204060, 0.3), 0x204060u);
  EXPECT_EQ(mix_colors(0xff0000, 0x0000ff, 1.0), 0x0000ffu);
}

TEST(Bev, RejectsBadInput) {
  Scene scene = test_scene();
  BevTrajectory bad;
  bad.label = "nan-plan";
  bad.trajectory.poses = {SE2(1, 0, 0), SE2(NAN, 0, 0)};
  EXPECT_THROW(render_bev(scene, {}, {bad}), Error);
  EXPECT_THROW(render_bev(scene, {40, 8}), Error);
  EXPECT_THROW(render_bev(scene, {0, 640}), Error);
  Scene nan_box = test_scene();
  nan_box.frames[Scene::kCurrentFrame].annotations[0].box.y = NAN;
  EXPECT_THROW(render_bev(nan_box), Error);
  Scene nan_ego = test_scene();
  nan_ego.frames[0].ego.pose.x = NAN;
  EXPECT_THROW(render_bev(nan_ego), Error);
  scene.frames.resize(5);
  EXPECT_THROW(render_bev(scene), Error);
}

TEST(Bev, DrawsASceneWithoutAMap) {
  Scene scene = test_scene();
  scene.map = nullptr;
  Image image = render_bev(scene);
  EXPECT_EQ(rgb_at_ego(image, 9, 0.5), bev_color::agent(AgentClass::vehicle));
  EXPECT_EQ(rgb_at_ego(image, -20, -1.0), bev_color::background);
}

TEST(Bev, ReadsOptionsFromConfig) {
  BevOptions o;
  ConfigReader ok(nlohmann::json{{"range_m", 30.0}, {"size_px", 320}, {"legend", false}}, "bev.json");
  read_config(ok, o);
  EXPECT_EQ(o.range_m, 30.0);
  EXPECT_EQ(o.size_px, 320);
  EXPECT_FALSE(o.legend);
  ConfigReader unknown(nlohmann::json{{"size", 320}}, "bev.json");
  EXPECT_THROW(read_config(unknown, o), Error);
  ConfigReader out_of_range(nlohmann::json{{"size_px", 10}}, "bev.json");
  EXPECT_THROW(read_config(out_of_range, o), Error);
}

}  // namespace
}  // namespace sgdrive
