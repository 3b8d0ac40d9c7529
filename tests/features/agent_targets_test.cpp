#include "features/agent_targets.h"

#include <gtest/gtest.h>

#include <cmath>

namespace sgdrive {
namespace {

Annotation box_at(double distance, double azimuth_deg, AgentClass cls = AgentClass::vehicle,
                  const std::string& token = "") {
  double a = azimuth_deg * M_PI / 180;
  Annotation an;
  an.cls = cls;
  an.box = {distance * std::cos(a), distance * std::sin(a), 0.8, 4.5, 1.9, 1.6, 0.3};
  an.track_token = token;
  return an;
}

std::vector<AgentTarget> select(const Frame& f, int max_agents = 50) {
  return safety_critical_agents(f, {}, AgentTargetConfig{}, max_agents);
}

TEST(AgentTargets, FrustumAngleAndRange) {
  Frame f;
  f.annotations = {box_at(31, 29, AgentClass::vehicle, "in"),       // (27.1, 15.0): selected
                   box_at(31, 31, AgentClass::vehicle, "wide"),     // outside ±30°
                   box_at(31, -31, AgentClass::vehicle, "wide-r"),
                   box_at(33, 0, AgentClass::vehicle, "far"),       // x = 33 > 32
                   box_at(31, -29, AgentClass::vehicle, "in-r"),
                   box_at(10, 180, AgentClass::vehicle, "behind")};
  auto out = select(f);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].track_token, "in");  // equal distances keep annotation order
  EXPECT_EQ(out[1].track_token, "in-r");

  // The range test is per coordinate (|x|, |y| ≤ 32), not a radius: 33 m at 29° is (28.9, 16.0).
  Frame g;
  g.annotations = {box_at(33, 29)};
  EXPECT_EQ(select(g).size(), 1u);
}

TEST(AgentTargets, ClassMappingAndStaticObjectsDropped) {
  EXPECT_EQ(agent_label(AgentClass::vehicle), 0);
  EXPECT_EQ(agent_label(AgentClass::pedestrian), 1);
  EXPECT_EQ(agent_label(AgentClass::bicycle), 2);
  EXPECT_EQ(agent_label(AgentClass::traffic_cone), -1);
  Frame f;
  f.annotations = {box_at(5, 0, AgentClass::bicycle), box_at(6, 0, AgentClass::traffic_cone),
                   box_at(7, 0, AgentClass::pedestrian), box_at(8, 0, AgentClass::barrier),
                   box_at(9, 0, AgentClass::generic_object), box_at(10, 0, AgentClass::czone_sign),
                   box_at(11, 0, AgentClass::vehicle)};
  auto out = select(f);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].label, 2);
  EXPECT_EQ(out[1].label, 1);
  EXPECT_EQ(out[2].label, 0);
}

TEST(AgentTargets, SortedByDistanceWithSevenDimensionalBoxes) {
  Frame f;
  f.annotations = {box_at(20, 10, AgentClass::vehicle, "a"), box_at(5, -20, AgentClass::vehicle, "b"),
                   box_at(12, 0, AgentClass::vehicle, "c")};
  auto out = select(f);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].track_token, "b");
  EXPECT_EQ(out[1].track_token, "c");
  EXPECT_EQ(out[2].track_token, "a");
  std::array<float, 7> c{12, 0, 0.8f, 4.5f, 1.9f, 1.6f, 0.3f};
  for (int k = 0; k < 7; ++k) EXPECT_NEAR(out[1].box[k], c[k], 1e-5) << k;
}

TEST(AgentTargets, AtMostTheQueryCountNearestFirst) {
  Frame f;
  for (int k = 30; k >= 1; --k) f.annotations.push_back(box_at(k, 0, AgentClass::vehicle, std::to_string(k)));
  auto out = select(f, 4);
  ASSERT_EQ(out.size(), 4u);
  EXPECT_EQ(out[0].track_token, "1");
  EXPECT_EQ(out[3].track_token, "4");
  EXPECT_TRUE(select(f, 0).empty());
}

TEST(AgentTargets, OptionalTrajectoryDistanceFilter) {
  Frame f;
  f.annotations = {box_at(20, 26.57, AgentClass::vehicle, "side"),  // ≈ (17.9, 8.9): 8.9 m from the path
                   box_at(10, 2, AgentClass::vehicle, "ahead")};
  std::vector<Vec2> path{{0, 0}, {10, 0}, {20, 0}};
  AgentTargetConfig c;
  EXPECT_EQ(safety_critical_agents(f, path, c, 50).size(), 2u);  // off by default
  c.trajectory_filter = true;
  EXPECT_EQ(safety_critical_agents(f, path, c, 50).size(), 2u);  // 16 m
  c.trajectory_filter_m = 5;
  auto out = safety_critical_agents(f, path, c, 50);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].track_token, "ahead");
}

}  // namespace
}  // namespace sgdrive
