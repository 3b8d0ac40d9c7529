#include "report/world_heads_figure.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"
#include "report/bev.h"

namespace sgdrive {
namespace {

uint32_t rgb_at(const Image& image, int x, int y) {
  const uint8_t* p = image.at(x, y);
  return uint32_t(p[0]) << 16 | uint32_t(p[1]) << 8 | p[2];
}

// The §6.1 grid, 100 × 100 × 16, at 8 px per metre: a panel is 400 px wide (50 m of y) and
// 448 px high (50 m of x plus 6 m behind), under a 30 px title, panels 8 px apart (ui = 1).
// Cell (ix, iy) covers pixels x ∈ [400 − 4(iy + 1), 400 − 4 iy), y ∈ [430 − 4(ix + 1), 430 − 4 ix)
// in panel 0; panel 1 starts 408 px to the right.
constexpr int kTitle = 30, kPanelShift = 408;
int cell_left(int iy) { return 400 - 4 * (iy + 1); }
int cell_top(int ix) { return kTitle + 400 - 4 * (ix + 1); }

OccupancyGrid empty_grid() { return OccupancyGrid{100, 100, 16, std::vector<uint8_t>(100 * 100 * 16, 0)}; }

AgentTarget agent(int label, float x, float y, float length, float width) {
  return {label, {x, y, 0, length, width, 1.5f, 0}, ""};
}

WorldFigure test_figure() {
  WorldFigure f;
  f.title = "sample 0123";
  WorldFigurePanel now;
  now.label = "t";
  now.truth = now.predicted = empty_grid();
  now.truth.cells[now.truth.index(20, 50, 3)] = 1;  // both
  now.predicted.cells[now.predicted.index(20, 50, 9)] = 1;
  now.truth.cells[now.truth.index(40, 10, 15)] = 1;         // truth only, at the top height
  now.predicted.cells[now.predicted.index(70, 90, 0)] = 1;  // prediction only
  now.predicted_agents = {agent(0, 30, 10, 4, 2)};
  now.agents = {agent(1, 20, -10, 1, 1)};
  now.goal = Vec2{40, 0};
  now.predicted_goal = Vec2{40, -10};
  for (int k = 1; k <= 8; ++k) now.path.poses.emplace_back(5.0 * k, 0, 0);
  for (int k = 1; k <= 8; ++k) now.predicted_path.poses.emplace_back(10.0 * k, 5.0 * k, 0);
  WorldFigurePanel future;
  future.label = "t+1 s";
  future.truth = empty_grid();
  future.truth.cells[future.truth.index(20, 50, 0)] = 1;
  f.panels = {now, future};
  return f;
}

class WorldFigureTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { image_ = new Image(render_world_figure(test_figure())); }
  static void TearDownTestSuite() { delete image_; }
  static Image* image_;
};
Image* WorldFigureTest::image_ = nullptr;

TEST_F(WorldFigureTest, PixelMappingPutsTheEgoAtTheGridOrigin) {
  WorldFigure f = test_figure();
  Vec2 corner = world_figure_px(f, 0, {50, 25});
  EXPECT_DOUBLE_EQ(corner.x, 0);
  EXPECT_DOUBLE_EQ(corner.y, kTitle);
  Vec2 origin = world_figure_px(f, 0, {0, 0});
  EXPECT_DOUBLE_EQ(origin.x, 200);
  EXPECT_DOUBLE_EQ(origin.y, kTitle + 400);
  EXPECT_DOUBLE_EQ(world_figure_px(f, 1, {0, 0}).x, 200 + kPanelShift);
  EXPECT_EQ(image_->width, 2 * 400 + 8);
  EXPECT_GT(image_->height, kTitle + 448 + 20);  // the legend below the panels
}

TEST_F(WorldFigureTest, CellsShowAgreementMaxOverHeight) {
  EXPECT_EQ(rgb_at(*image_, cell_left(50) + 1, cell_top(20) + 1), world_color::occupied_both);
  EXPECT_EQ(rgb_at(*image_, cell_left(10) + 2, cell_top(40) + 2), world_color::occupied_truth);
  EXPECT_EQ(rgb_at(*image_, cell_left(90) + 1, cell_top(70) + 2), world_color::occupied_predicted);
  EXPECT_EQ(rgb_at(*image_, cell_left(20) + 1, cell_top(80) + 1), world_color::grid_area);
  // The future panel has its own cells: truth only there.
  EXPECT_EQ(rgb_at(*image_, kPanelShift + cell_left(50) + 1, cell_top(20) + 1), world_color::occupied_truth);
  EXPECT_EQ(rgb_at(*image_, kPanelShift + cell_left(10) + 2, cell_top(40) + 2), world_color::grid_area);
  // Behind the grid (x < 0) is outside it.
  EXPECT_EQ(rgb_at(*image_, 20, kTitle + 440), bev_color::background);
}

TEST_F(WorldFigureTest, PredictedBoxesFilledGroundTruthOutlined) {
  // Predicted vehicle 4 × 2 m at (30, 10): pixels x 112–128, y 174–206; its heading tick at x = 120.
  EXPECT_EQ(rgb_at(*image_, 116, 196), world_color::predicted_agent(0));
  EXPECT_EQ(rgb_at(*image_, 124, 180), world_color::predicted_agent(0));
  // GT pedestrian 1 × 1 m at (20, −10): edges at x = 276 and 284, y = 266 and 274, 2 px wide.
  uint32_t pedestrian = bev_color::agent(AgentClass::pedestrian);
  EXPECT_EQ(rgb_at(*image_, 276, 271), pedestrian);
  EXPECT_EQ(rgb_at(*image_, 283, 271), pedestrian);
  EXPECT_EQ(rgb_at(*image_, 278, 272), world_color::grid_area);  // outlined, not filled
}

TEST_F(WorldFigureTest, GoalsTrajectoriesAndEgo) {
  // GT goal (40, 0): a ring of 1 m (8 px) around pixel (200, 110), open inside.
  EXPECT_EQ(rgb_at(*image_, 207, 110), bev_color::future);
  EXPECT_EQ(rgb_at(*image_, 203, 106), world_color::grid_area);
  // Predicted goal (40, −10): a diamond at (280, 110).
  EXPECT_EQ(rgb_at(*image_, 280, 110), world_color::prediction);
  // The predicted path's pose (10, 5) at pixel (160, 350); the GT path along x = 200.
  EXPECT_EQ(rgb_at(*image_, 159, 349), world_color::prediction);
  EXPECT_EQ(rgb_at(*image_, 199, 300), bev_color::future);
  // The ego footprint at the origin, 0.56 m ahead and 0.44 m right of the rear axle.
  EXPECT_EQ(rgb_at(*image_, 203, 425), bev_color::ego);
  EXPECT_EQ(rgb_at(*image_, kPanelShift + 203, 425), bev_color::ego);
}

TEST(WorldFigure, CameraBesideThePanels) {
  WorldFigure f = test_figure();
  f.panels.resize(1);
  f.camera = Image(100, 50);
  for (size_t i = 0; i < f.camera.pixels.size(); i += 3)
    f.camera.pixels[i] = 0x12, f.camera.pixels[i + 1] = 0x34, f.camera.pixels[i + 2] = 0x56;
  Image image = render_world_figure(f);
  // Scaled to the panel's 448 px height: 896 px wide, after the panel and an 8 px gap.
  EXPECT_EQ(image.width, 400 + 8 + 896);
  EXPECT_EQ(rgb_at(image, 408 + 100, kTitle + 100), 0x123456u);
  EXPECT_EQ(rgb_at(image, 408 + 890, kTitle + 440), 0x123456u);
}

TEST(WorldFigure, BadInputIsAnError) {
  WorldFigure wrong_grid = test_figure();
  wrong_grid.panels[1].predicted = OccupancyGrid{10, 10, 16, std::vector<uint8_t>(1600, 0)};
  EXPECT_THROW(render_world_figure(wrong_grid), Error);
  WorldFigure bad_goal = test_figure();
  bad_goal.panels[0].goal = Vec2{std::nan(""), 0};
  EXPECT_THROW(render_world_figure(bad_goal), Error);
  WorldFigure bad_label = test_figure();
  bad_label.panels[0].agents[0].label = 3;
  EXPECT_THROW(render_world_figure(bad_label), Error);
  WorldFigure bad_scale = test_figure();
  bad_scale.px_per_m = 0;
  EXPECT_THROW(render_world_figure(bad_scale), Error);
  WorldFigure no_panels = test_figure();
  no_panels.panels.clear();
  EXPECT_THROW(render_world_figure(no_panels), Error);
}

}  // namespace
}  // namespace sgdrive
