#include "metrics/metric_cache.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "common/rng.h"
#include "scene/ego_vehicle.h"
#include "simworld/generate.h"
#include "simworld/simulation.h"
#include "simworld/town.h"

namespace sgdrive {
namespace {

// --- Scene -> world objects (docs/reference/navsim.md §8) ------------------------------------------------------

Annotation annotation(const std::string& track, AgentClass cls, double x, double y, double yaw, Vec2 velocity = {},
                      double length = 4, double width = 2) {
  Annotation a;
  a.cls = cls;
  a.box.x = x, a.box.y = y, a.box.heading = yaw, a.box.length = length, a.box.width = width;
  a.velocity = velocity;
  a.track_token = track;
  return a;
}

TEST(WorldObjects, BoxesAndVelocitiesRotateIntoTheWorld) {
  Frame frame;
  frame.ego.pose = SE2(100, 50, M_PI / 2);
  frame.annotations = {annotation("car", AgentClass::vehicle, 10, 0, 0, {2, 0}),
                       annotation("cone", AgentClass::traffic_cone, 0, -3, 3.0, {1, 1})};
  std::vector<WorldObject> objects = world_objects(frame);
  ASSERT_EQ(objects.size(), 2u);
  // 10 m ahead of an ego facing +y is 10 m further up y.
  EXPECT_NEAR(objects[0].box.center.x, 100, 1e-12);
  EXPECT_NEAR(objects[0].box.center.y, 60, 1e-12);
  EXPECT_NEAR(objects[0].box.center.heading, M_PI / 2, 1e-12);
  EXPECT_NEAR(objects[0].velocity.x, 0, 1e-12);
  EXPECT_NEAR(objects[0].velocity.y, 2, 1e-12);
  EXPECT_EQ(objects[0].token, "car");
  // 3 m to the right of an ego facing +y is +x; yaw 3 + pi/2 wraps to 3 + pi/2 - 2 pi.
  EXPECT_NEAR(objects[1].box.center.x, 103, 1e-12);
  EXPECT_NEAR(objects[1].box.center.y, 50, 1e-12);
  EXPECT_NEAR(objects[1].box.center.heading, 3 + M_PI / 2 - 2 * M_PI, 1e-12);
  EXPECT_EQ(objects[1].velocity.x, 0);  // static classes carry no velocity
  EXPECT_EQ(objects[1].velocity.y, 0);
}

TEST(WorldObjects, OnlyRedLightsAreRed) {
  Frame frame;
  frame.traffic_lights = {{5, TrafficLightState::red}, {6, TrafficLightState::yellow}, {7, TrafficLightState::unknown},
                          {8, TrafficLightState::red}};
  EXPECT_EQ(red_lane_connectors(frame), (std::vector<MapId>{5, 8}));
}

// --- a small hand-built map ------------------------------------------------------------------------
//
//   roadblock 1: [0, 20] x [0, 10], lanes 11 (y 0..5) and 12 (y 5..10), heading +x
//   roadblock connector 3: [20, 30] x [0, 5], lane connector 31 (11 -> 21), on the route
//   roadblock connector 6: [20, 30] x [5, 10], lane connector 61 (12 -> 21), off the route
//   intersection 4: [20, 30] x [0, 10]
//   roadblock 2: [300, 320] x [0, 10] with lane 21: beyond the 100 m square around (10, 5)

Ring rectangle(double x0, double y0, double x1, double y1) { return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}; }

std::shared_ptr<Map> small_map() {
  auto map = std::make_shared<Map>();
  map->name = "small";
  auto lane = [](MapId id, MapId roadblock, int index, Ring polygon, double y) {
    Lane l;
    l.id = id, l.roadblock_id = roadblock, l.lane_index = index, l.polygon = polygon;
    l.baseline = Polyline({{polygon[0].x, y}, {polygon[1].x, y}});
    return l;
  };
  map->lanes = {lane(11, 1, 1, rectangle(0, 0, 20, 5), 2.5), lane(12, 1, 0, rectangle(0, 5, 20, 10), 7.5),
                lane(21, 2, 0, rectangle(300, 0, 320, 10), 5)};
  auto connector = [](MapId id, MapId rbc, MapId from, MapId to, Ring polygon, double y) {
    LaneConnector c;
    c.id = id, c.roadblock_connector_id = rbc, c.exit_lane = from, c.entry_lane = to, c.polygon = polygon;
    c.baseline = Polyline({{20, y}, {30, y}});
    c.has_traffic_light = true;
    return c;
  };
  map->lane_connectors = {connector(31, 3, 11, 21, rectangle(20, 0, 30, 5), 2.5),
                          connector(61, 6, 12, 21, rectangle(20, 5, 30, 10), 7.5)};
  Roadblock near, far;
  near.id = 1, near.polygon = rectangle(0, 0, 20, 10);
  far.id = 2, far.polygon = rectangle(300, 0, 320, 10);
  map->roadblocks = {near, far};
  RoadblockConnector straight, left;
  straight.id = 3, straight.polygon = rectangle(20, 0, 30, 5), straight.from_roadblock = 1, straight.to_roadblock = 2;
  left.id = 6, left.polygon = rectangle(20, 5, 30, 10), left.from_roadblock = 1, left.to_roadblock = 2;
  map->roadblock_connectors = {straight, left};
  map->intersections = {{4, rectangle(20, 0, 30, 10)}};
  map->finalize();
  return map;
}

std::vector<std::pair<DrivableLayer, MapId>> contents(const DrivableAreaMap& area, const std::vector<size_t>& which) {
  std::vector<std::pair<DrivableLayer, MapId>> out;
  for (size_t i : which) out.emplace_back(area.polygons()[i].layer, area.polygons()[i].id);
  std::sort(out.begin(), out.end());
  return out;
}

TEST(DrivableArea, ObjectsNearTheEgoWithTheirLanes) {
  auto map = small_map();
  DrivableAreaMap area(*map, {10, 5});
  std::vector<size_t> all(area.polygons().size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = i;
  using L = DrivableLayer;
  // Roadblock 2 and its lane 21 lie > 100 m away; connectors come in, their roadblock connectors do not.
  EXPECT_EQ(contents(area, all), (std::vector<std::pair<L, MapId>>{
                                     {L::roadblock, 1}, {L::lane, 11}, {L::lane, 12}, {L::lane_connector, 31},
                                     {L::lane_connector, 61}, {L::intersection, 4}}));
}

TEST(DrivableArea, StrictInterior) {
  auto map = small_map();
  DrivableAreaMap area(*map, {10, 5});
  using L = DrivableLayer;
  EXPECT_EQ(contents(area, area.containing({10, 2})), (std::vector<std::pair<L, MapId>>{{L::roadblock, 1}, {L::lane, 11}}));
  // On the line between lanes 11 and 12: inside the roadblock only.
  EXPECT_EQ(contents(area, area.containing({10, 5})), (std::vector<std::pair<L, MapId>>{{L::roadblock, 1}}));
  // On the roadblock's outer edge and its corner: inside nothing.
  EXPECT_TRUE(area.containing({0, 2}).empty());
  EXPECT_TRUE(area.containing({0, 0}).empty());
  EXPECT_TRUE(area.in_layer({25, 2}, L::intersection));
  EXPECT_FALSE(area.in_layer({25, 2}, L::roadblock));
  EXPECT_TRUE(area.containing({50, 5}).empty());
}

TEST(DrivableArea, RouteLaneIdsKnowTheLayer) {
  auto map = small_map();
  RouteLaneIds route{route_lanes(*map, route_blocks(*map, {1, 3, 1}))};  // duplicates removed
  EXPECT_EQ(route.lanes.size(), 3u);
  EXPECT_TRUE(route.contains(11, false));
  EXPECT_TRUE(route.contains(12, false));
  EXPECT_TRUE(route.contains(31, true));
  EXPECT_FALSE(route.contains(31, false));  // no lane 31
  EXPECT_FALSE(route.contains(61, true));   // connector off the route
}

// --- the ground-truth observation --------------------------------------------------------------

// 14 frames at 2 Hz with the ego parked at the origin facing +x (so ego frame = world frame).
Scene parked_scene(std::shared_ptr<Map> map) {
  Scene scene;
  scene.metadata.token = "parked";
  scene.map = std::move(map);
  scene.frames.resize(Scene::kNumFrames);
  for (int k = 0; k < Scene::kNumFrames; ++k) {
    scene.frames[k].token = make_token(k);
    scene.frames[k].timestamp_us = int64_t(k) * 500000;
  }
  scene.frames[Scene::kCurrentFrame].roadblock_ids = {1, 3};
  return scene;
}

Frame& future(Scene& scene, int k) { return scene.frames[Scene::kCurrentFrame + k]; }

const WorldObject* find(const OccupancyMap& step, const std::string& token) {
  for (const WorldObject& o : step.objects())
    if (o.token == token) return &o;
  return nullptr;
}

TEST(Observation, InterpolatesWithinTheSightings) {
  Scene scene = parked_scene(small_map());
  future(scene, 0).annotations = {annotation("a", AgentClass::vehicle, 0, 0, 0, {10, 0}, 4, 2),
                                  annotation("c", AgentClass::vehicle, 0, 20, 0),
                                  annotation("d", AgentClass::vehicle, 0, -20, 3.0)};
  future(scene, 1).annotations = {annotation("a", AgentClass::vehicle, 5, 0, 0, {0, 0}, 6, 3),
                                  annotation("d", AgentClass::vehicle, 0, -20, -3.0)};
  future(scene, 2).annotations = {annotation("b", AgentClass::pedestrian, 7, 3, 1.0, {1, 0}, 0.5, 0.5),
                                  annotation("c", AgentClass::vehicle, 10, 20, 0)};
  Observation v1 = build_observation(scene, NavsimVersion::v1);
  ASSERT_EQ(v1.steps.size(), 51u);
  EXPECT_EQ(build_observation(scene, NavsimVersion::v2).steps.size(), 41u);

  // a: x = 0 at 0 s, 5 at 0.5 s -> 1 at 0.1 s; vx 10 -> 0 gives 8; size of the first sighting.
  const WorldObject* a = find(v1.steps[1], "a");
  ASSERT_NE(a, nullptr);
  EXPECT_NEAR(a->box.center.x, 1, 1e-12);
  EXPECT_NEAR(a->velocity.x, 8, 1e-12);
  EXPECT_EQ(a->box.length, 4);
  EXPECT_EQ(a->box.width, 2);
  EXPECT_NE(find(v1.steps[5], "a"), nullptr);
  EXPECT_EQ(find(v1.steps[6], "a"), nullptr);  // after its last sighting

  // b: seen once at 1 s, held unchanged over the whole horizon (also before it was seen).
  for (const OccupancyMap& step : v1.steps) {
    const WorldObject* b = find(step, "b");
    ASSERT_NE(b, nullptr);
    EXPECT_EQ(b->box.center.x, 7);
    EXPECT_EQ(b->box.center.y, 3);
    EXPECT_EQ(b->box.center.heading, 1.0);
    EXPECT_EQ(b->cls, AgentClass::pedestrian);
  }

  // c: frames 0 and 2 only -> interpolated across the gap, gone after 1 s.
  const WorldObject* c = find(v1.steps[7], "c");
  ASSERT_NE(c, nullptr);
  EXPECT_NEAR(c->box.center.x, 7, 1e-12);
  EXPECT_NE(find(v1.steps[10], "c"), nullptr);
  for (int i = 11; i < 51; ++i) EXPECT_EQ(find(v1.steps[i], "c"), nullptr) << i;

  // d: heading 3.0 -> -3.0 turns by 2 pi - 6 through pi, not by -6 through 0.
  const WorldObject* d = find(v1.steps[3], "d");
  ASSERT_NE(d, nullptr);
  EXPECT_NEAR(d->box.center.heading, wrap_angle(3.0 + 0.6 * (2 * M_PI - 6)), 1e-12);
  EXPECT_LT(d->box.center.heading, -3.0);  // just past pi, wrapped

  EXPECT_TRUE(v1.steps[0].red_lights().empty());  // v1 has no red lights
}

TEST(Observation, CollisionQueriesFindIntersectingBoxes) {
  Scene scene = parked_scene(small_map());
  future(scene, 0).annotations = {annotation("near", AgentClass::vehicle, 10, 0, 0),
                                  annotation("far", AgentClass::vehicle, 50, 0, 0)};
  Observation v1 = build_observation(scene, NavsimVersion::v1);
  const OccupancyMap& step = v1.steps[0];
  ASSERT_EQ(step.size(), 2u);
  // The "near" box spans x 8..12; a box centred at x = 6.5 with length 3 reaches x = 8 (touching).
  OrientedBox touching{SE2(6.5, 0, 0), 3, 2}, clear{SE2(6, 0, 0), 3, 2};
  std::vector<size_t> hits = step.intersecting(touching.corners());
  ASSERT_EQ(hits.size(), 1u);
  EXPECT_EQ(step.token(hits[0]), "near");
  EXPECT_TRUE(step.intersecting(clear.corners()).empty());
  // A 2 m square turned 45° (|x − cx| + |y − cy| ≤ √2) whose bounds overlap the corner (12, 1)
  // of "near": centred at (13, 2) the corner is √2·√2 = 2 > √2 away in that norm (no contact),
  // centred at (12.5, 1.5) 1 < √2 (contact).
  OrientedBox diamond_clear{SE2(13, 2, M_PI / 4), 2, 2}, diamond_hit{SE2(12.5, 1.5, M_PI / 4), 2, 2};
  EXPECT_TRUE(step.intersecting(diamond_clear.corners()).empty());
  EXPECT_EQ(step.intersecting(diamond_hit.corners()), std::vector<size_t>{0});
  // Both boxes at once: the query spans x 8..52.
  EXPECT_EQ(step.intersecting(OrientedBox{SE2(30, 0, 0), 44, 1}.corners()), (std::vector<size_t>{0, 1}));
}

TEST(Observation, RedLightsOfOnRouteConnectorsOnly) {
  Scene scene = parked_scene(small_map());
  future(scene, 0).traffic_lights = {{31, TrafficLightState::red}, {61, TrafficLightState::red}};
  future(scene, 1).traffic_lights = {{31, TrafficLightState::green}, {61, TrafficLightState::red}};
  future(scene, 2).traffic_lights = {{31, TrafficLightState::red}, {61, TrafficLightState::red}};
  Observation v2 = build_observation(scene, NavsimVersion::v2);
  for (int i = 0; i < 41; ++i) {
    const OccupancyMap& step = v2.steps[i];
    bool red = i < 5 || (i >= 10 && i < 15);  // 2 Hz statuses held for 5 steps
    ASSERT_EQ(step.size(), red ? 1u : 0u) << i;
    if (!red) continue;
    EXPECT_TRUE(step.is_red_light(0));
    EXPECT_EQ(step.token(0), "red_light_31");
    EXPECT_EQ(step.red_lights()[0].lane_connector_id, 31);
  }
  // The light's polygon is the connector's: an ego box inside [20, 30] x [0, 5] hits it.
  EXPECT_EQ(v2.steps[0].intersecting(OrientedBox{SE2(25, 2.5, 0), 2, 1}.corners()).size(), 1u);
  EXPECT_TRUE(v2.steps[0].intersecting(OrientedBox{SE2(25, 7.5, 0), 2, 1}.corners()).empty());
  EXPECT_TRUE(build_observation(scene, NavsimVersion::v1).steps[0].red_lights().empty());
}

TEST(Observation, V2RemovesObjectsOverlappingTheInitialEgoBox) {
  // The parked ego's box spans x -1.127..4.049, y ±1.1485. "overlap" (x 0..4 at t = 0) leaves
  // later; "later" reaches the ego only at 1 s; "touching" ends exactly at the rear bumper.
  Scene scene = parked_scene(small_map());
  for (int k = 0; k < 9; ++k) {
    future(scene, k).annotations = {annotation("overlap", AgentClass::vehicle, 2 + 10 * k, 0, 0),
                                    annotation("later", AgentClass::vehicle, 30 - 15 * std::min(k, 2), 0, 0),
                                    annotation("touching", AgentClass::barrier, -3.127, 0, 0)};
  }
  Observation v2 = build_observation(scene, NavsimVersion::v2);
  remove_initial_overlaps(v2, ego_vehicle::footprint(scene.current().ego.pose));
  for (const OccupancyMap& step : v2.steps) {
    EXPECT_EQ(find(step, "overlap"), nullptr);
    EXPECT_NE(find(step, "later"), nullptr);
    EXPECT_EQ(find(step, "touching"), nullptr);  // intersects includes touching (§12)
  }
  // build_metric_cache applies it for v2 only.
  MetricCache v1_cache = build_metric_cache(scene, NavsimVersion::v1);
  MetricCache v2_cache = build_metric_cache(scene, NavsimVersion::v2);
  EXPECT_NE(find(v1_cache.observation.steps[20], "overlap"), nullptr);
  EXPECT_EQ(find(v2_cache.observation.steps[20], "overlap"), nullptr);
  EXPECT_NE(find(v2_cache.observation.steps[20], "later"), nullptr);
  ASSERT_EQ(v2_cache.past_human_states.size(), 4u);
  EXPECT_EQ(v2_cache.past_human_states[0].time_us, 0);
  EXPECT_EQ(v2_cache.past_human_states[3].time_us, 1'500'000);
}

TEST(MetricCache, EgoVelocityAndAccelerationAreHeldInFloat32) {
  // NAVSIM's scene loader keeps them as float32 (docs/reference/navsim.md §12): 0.1 m/s becomes 0.100000001490116.
  Scene scene = parked_scene(small_map());
  for (Frame& f : scene.frames) {
    f.ego.pose = SE2(664000.123456789, 3997000.987654321, 0.3);
    f.ego.velocity = {0.1, -0.3};
    f.ego.acceleration = {1.7, 0.01};
  }
  const MetricCache cache = build_metric_cache(scene, NavsimVersion::v2);
  EXPECT_EQ(cache.ego.velocity.x, double(0.1f));
  EXPECT_EQ(cache.ego.velocity.y, double(-0.3f));
  EXPECT_EQ(cache.ego.acceleration.x, double(1.7f));
  EXPECT_EQ(cache.ego.acceleration.y, double(0.01f));
  EXPECT_NE(cache.ego.velocity.x, 0.1);
  // The world pose stays float64, and the history HC reads goes through the same loader.
  EXPECT_EQ(cache.ego.pose.x, 664000.123456789);
  ASSERT_EQ(cache.past_human_states.size(), 4u);
  EXPECT_EQ(cache.past_human_states[0].vx, double(0.1f));
  EXPECT_EQ(cache.past_human_states[0].ax, double(1.7f));
}

TEST(Observation, RejectsShortScenes) {
  Scene scene = parked_scene(small_map());
  scene.frames.resize(Scene::kCurrentFrame + 9);  // enough for v2 (0..4 s), not for v1
  EXPECT_NO_THROW(build_observation(scene, NavsimVersion::v2));
  EXPECT_THROW(build_observation(scene, NavsimVersion::v1), Error);
}

// --- a cache from a generated scene ----------------------------------------------------------

Scene generated_scene() {
  std::shared_ptr<Map> map = generate_town(TownConfig{}, 4242, "cache-town");
  SimulationConfig config;
  config.duration_s = Scene::kNumFrames * 0.5;
  config.warmup_s = 2;
  SimulatedLog log = simulate_log(*map, config, Rng(17));
  Scene scene;
  scene.map = map;
  for (int k = 0; k < Scene::kNumFrames; ++k) scene.frames.push_back(record_frame(log.frames.at(k), make_token(k), 80));
  scene.metadata.token = scene.current().token;
  return scene;
}

TEST(MetricCache, FromAGeneratedScene) {
  Scene scene = generated_scene();
  const Frame& current = scene.current();
  ASSERT_FALSE(current.annotations.empty());
  MetricCache v1 = build_metric_cache(scene, NavsimVersion::v1);
  MetricCache v2 = build_metric_cache(scene, NavsimVersion::v2);
  EXPECT_EQ(v1.token, current.token);
  EXPECT_EQ(v1.observation.steps.size(), 51u);
  EXPECT_EQ(v2.observation.steps.size(), 41u);
  EXPECT_EQ(v1.ego.pose.x, current.ego.pose.x);
  EXPECT_EQ(v1.human_trajectory.poses.size(), 8u);
  EXPECT_FALSE(v1.centerline.empty());
  EXPECT_FALSE(v1.route_lanes.lanes.empty());

  // The ego's footprint corners lie on drivable ground (roadblock, intersection or car park).
  for (Vec2 corner : ego_vehicle::footprint(current.ego.pose).corners()) {
    bool drivable = false;
    for (size_t i : v1.drivable_area.containing(corner))
      drivable |= !is_lane_layer(v1.drivable_area.polygons()[i].layer);
    EXPECT_TRUE(drivable) << corner.x << ", " << corner.y;
  }

  // Every current annotation is at step 0, where the ego pose puts it.
  for (const Annotation& a : current.annotations) {
    const WorldObject* o = find(v1.observation.steps[0], a.track_token);
    ASSERT_NE(o, nullptr) << a.track_token;
    Vec2 expected = current.ego.pose.position() + Vec2(a.box.x, a.box.y).rotated(current.ego.pose.heading);
    EXPECT_NEAR(o->box.center.x, expected.x, 1e-9);
    EXPECT_NEAR(o->box.center.y, expected.y, 1e-9);
  }
  // Red lights (v2 only) are on-route connectors.
  for (const OccupancyMap& step : v2.observation.steps)
    for (const auto& light : step.red_lights()) EXPECT_TRUE(v2.route_lanes.contains(light.lane_connector_id, true));
}

}  // namespace
}  // namespace sgdrive
