#include "features/image_objects.h"

#include <gtest/gtest.h>

#include <cmath>

#include "common/error.h"

#include "features/agent_targets.h"

namespace sgdrive {
namespace {

// An 80 × 40 pinhole camera at the ego origin looking along +x, f = 40 px, principal point
// (40, 20): a point (x, y, z) lands at u = 40 − 40 y / x, v = 20 − 40 z / x. Cells are 10 × 10 px
// in an 8 × 4 grid.
CameraCalibration forward_camera() {
  CameraCalibration cam;
  cam.width = 80, cam.height = 40;
  cam.intrinsics = {40, 0, 40, 0, 40, 20, 0, 0, 1};
  cam.sensor2ego_rotation = {0, 0, 1, -1, 0, 0, 0, -1, 0};  // columns: camera x = −y, y = −z, z = +x
  return cam;
}

Annotation box(AgentClass cls, double x, double y, double size, double height) {
  Annotation a;
  a.cls = cls;
  a.box = {x, y, 0, size, size, height, 0};
  return a;
}

std::vector<int> object_cells(const ImageObjects& o) {
  std::vector<int> cells;
  for (size_t k = 0; k < o.labels.size(); ++k)
    if (o.labels[k] != kAgentNoObject) cells.push_back(int(k));
  return cells;
}

TEST(ImageObjects, CellsUnderTheProjectedBox) {
  // A 2 m cube at x = 10: u ∈ [40 − 40/9, 40 + 40/9] = [35.6, 44.4], v ∈ [15.6, 24.4] → columns 3–4,
  // rows 1–2, i.e. cells 11, 12, 19, 20.
  const ImageObjects o = image_objects(forward_camera(), {box(AgentClass::vehicle, 10, 0, 2, 2)}, 8, 4, 40);
  EXPECT_EQ(object_cells(o), (std::vector<int>{11, 12, 19, 20}));
  EXPECT_EQ(o.labels[11], 0);
  EXPECT_FLOAT_EQ(o.centres[2 * 20], 10);
  EXPECT_FLOAT_EQ(o.centres[2 * 20 + 1], 0);
  EXPECT_FLOAT_EQ(o.centres[2 * 0], 0);
}

TEST(ImageObjects, TheNearestOverlappingBoxTakesTheCell) {
  // A pedestrian at x = 5 (u ∈ [37.9, 42.1], v ∈ [15.8, 24.2]) in front of the cube covers the same 4 cells.
  const ImageObjects o = image_objects(
      forward_camera(), {box(AgentClass::vehicle, 10, 0, 2, 2), box(AgentClass::pedestrian, 5, 0, 0.5, 1)}, 8, 4, 40);
  EXPECT_EQ(object_cells(o), (std::vector<int>{11, 12, 19, 20}));
  for (int cell : object_cells(o)) {
    EXPECT_EQ(o.labels[size_t(cell)], 1);
    EXPECT_FLOAT_EQ(o.centres[2 * size_t(cell)], 5);
  }
}

TEST(ImageObjects, ClippedAtTheBorderAndDroppedOutsideTheRules) {
  // A cube at (10, 10): u ∈ [40 − 40·11/9, 40 − 40·9/11] = [−8.9, 7.3] → clipped to column 0, rows 1–2.
  const ImageObjects edge = image_objects(forward_camera(), {box(AgentClass::bicycle, 10, 10, 2, 2)}, 8, 4, 40);
  EXPECT_EQ(object_cells(edge), (std::vector<int>{8, 16}));
  EXPECT_EQ(edge.labels[8], 2);
  EXPECT_FLOAT_EQ(edge.centres[2 * 8 + 1], 10);
  // Behind the camera, straddling it, beyond max_range_m, outside the image, or not a head class.
  const ImageObjects none = image_objects(forward_camera(),
                                          {box(AgentClass::vehicle, -10, 0, 2, 2), box(AgentClass::vehicle, 0.5, 0, 2, 2),
                                           box(AgentClass::vehicle, 41, 0, 2, 2), box(AgentClass::vehicle, 10, 30, 2, 2),
                                           box(AgentClass::traffic_cone, 10, 0, 2, 2)},
                                          8, 4, 40);
  EXPECT_TRUE(object_cells(none).empty());
  EXPECT_EQ(none.labels.size(), 32u);
  EXPECT_EQ(none.centres.size(), 64u);
}

TEST(ImageObjects, ScoresByHand) {
  // Cells: vehicle, empty, pedestrian, empty; called: vehicle, vehicle, bicycle, empty.
  const ImageObjects truth{2, 2, {0, 3, 1, 3}, {10, 0, 0, 0, 5, 5, 0, 0}};
  const ImageObjects called{2, 2, {0, 0, 2, 3}, {13, 4, 1, 1, 5, 5, 9, 9}};
  const auto s = image_object_scores({truth}, {called});
  EXPECT_EQ(s.at("cells"), 4);
  EXPECT_EQ(s.at("object_cells"), 2);
  EXPECT_EQ(s.at("predicted_object_cells"), 3);
  EXPECT_DOUBLE_EQ(s.at("precision"), 2.0 / 3);
  EXPECT_DOUBLE_EQ(s.at("recall"), 1);
  EXPECT_DOUBLE_EQ(s.at("class_accuracy"), 0.5);
  EXPECT_DOUBLE_EQ(s.at("centre_error_m"), (5 + 0) / 2.0);  // |(3, 4)| and 0
  const ImageObjects none{2, 2, {3, 3, 3, 3}, std::vector<float>(8, 0)};
  EXPECT_TRUE(std::isnan(image_object_scores({none}, {none}).at("precision")));
  EXPECT_THROW(image_object_scores({truth}, {}), Error);
}

}  // namespace
}  // namespace sgdrive
