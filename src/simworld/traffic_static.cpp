#include "simworld/traffic_static.h"

#include <algorithm>
#include <cmath>

#include "geometry/polygon.h"
#include "simworld/traffic_vehicles.h"

namespace sgdrive {
namespace {

// Room left between parked bodies and between objects and everything else, m.
constexpr double kParkedSpacing = 0.4;
constexpr double kObjectSpacing = 1.0;
// Objects stay this far from a lane's ends: clear of crosswalks, stop lines and junction mouths.
constexpr double kObjectEndClearance = 25.0;
// Average car-park area per parked vehicle (bay plus its share of the aisle), m^2.
constexpr double kCarparkAreaPerVehicle = 25.0;

OrientedBox grown(const OrientedBox& b, double margin) { return {b.center, b.length + 2 * margin, b.width + 2 * margin}; }

bool overlaps_any(const OrientedBox& box, const std::vector<StaticActor>& placed, double margin) {
  OrientedBox g = grown(box, margin);
  return std::any_of(placed.begin(), placed.end(), [&](const StaticActor& a) { return g.overlaps(a.box); });
}

bool touches_layer(const Map& map, const OrientedBox& box, std::initializer_list<MapLayer> layers) {
  auto corners = box.corners();
  for (MapLayer layer : layers) {
    for (Vec2 c : corners)
      if (!map.containing(c, layer).empty()) return true;
    if (!map.containing(box.center.position(), layer).empty()) return true;
  }
  return false;
}

int count_for(double length_m, double per_km, Rng& rng) { return int(std::floor(length_m / 1000 * per_km + rng.uniform())); }

struct LanePoint {
  SE2 pose;          // on the baseline
  double half_width;  // of the lane there
};

LanePoint lane_point(const Lane& lane, double s) {
  SE2 pose = lane.baseline.pose_at(s);
  return {pose, distance_to_ring_boundary(lane.polygon, pose.position())};
}

void park_at_kerbs(const Map& map, const std::vector<const Lane*>& lanes, const StaticPlacement& config, Rng& rng,
                   std::vector<StaticActor>& placed) {
  for (const Lane* lane : lanes) {
    double length = lane->baseline.length();
    for (int n = count_for(length, config.parked_per_km, rng); n > 0; --n) {
      if (length < 30) break;
      LanePoint at = lane_point(*lane, rng.uniform(12, length - 12));
      VehicleBody body = draw_vehicle_body(rng);
      if (body.length > 6) continue;  // no trucks at the kerb
      OrientedBox box{SE2(at.pose.apply({0, -(at.half_width + 0.3 + body.width / 2)}), at.pose.heading), body.length, body.width};
      // Room at the kerb: nothing but bare ground outside the lane edge.
      if (touches_layer(map, box, {MapLayer::roadblock, MapLayer::intersection, MapLayer::walkway, MapLayer::crosswalk,
                                   MapLayer::carpark_area}))
        continue;
      if (overlaps_any(box, placed, kParkedSpacing)) continue;
      placed.push_back({AgentClass::vehicle, box, body.height});
    }
  }
}

double carpark_axis(const Ring& ring) {
  double best = 0, heading = 0;
  for (size_t i = 0; i < ring.size(); ++i) {
    Vec2 d = ring[(i + 1) % ring.size()] - ring[i];
    if (d.norm() > best) best = d.norm(), heading = std::atan2(d.y, d.x);
  }
  return heading;
}

void park_in_carparks(const Map& map, const StaticPlacement& config, Rng& rng, std::vector<StaticActor>& placed) {
  for (const auto& park : map.carpark_areas) {
    if (park.polygon.size() < 3) continue;
    int wanted = int(config.carpark_fill * std::abs(signed_area(park.polygon)) / kCarparkAreaPerVehicle);
    double axis = carpark_axis(park.polygon);
    Bounds b = bounds_of(park.polygon);
    for (int tries = 0; wanted > 0 && tries < 40 * wanted; ++tries) {
      VehicleBody body = draw_vehicle_body(rng);
      if (body.length > 6) continue;
      double heading = axis + (rng.bernoulli(0.5) ? M_PI / 2 : 0) + (rng.bernoulli(0.5) ? M_PI : 0);
      OrientedBox box{SE2(rng.uniform(b.min_x, b.max_x), rng.uniform(b.min_y, b.max_y), wrap_angle(heading)), body.length,
                      body.width};
      auto corners = box.corners();
      bool inside = std::all_of(corners.begin(), corners.end(), [&](Vec2 c) {
        return point_in_ring(park.polygon, c) && distance_to_ring_boundary(park.polygon, c) > 0.3;
      });
      if (!inside || touches_layer(map, box, {MapLayer::roadblock, MapLayer::lane_connector}) ||
          overlaps_any(box, placed, kParkedSpacing))
        continue;
      placed.push_back({AgentClass::vehicle, box, body.height});
      --wanted;
    }
  }
}

// One object or a short row of cones at the right edge of a lane, reaching `intrusion` metres
// into it.
std::vector<StaticActor> draw_object_group(const Lane& lane, double s, double intrusion, Rng& rng) {
  std::vector<StaticActor> group;
  auto at_edge = [&](double s_at, double length, double width, double height, double reach, AgentClass cls, double yaw) {
    LanePoint p = lane_point(lane, s_at);
    double c = std::abs(std::cos(yaw)), sn = std::abs(std::sin(yaw));
    double lateral_extent = sn * length / 2 + c * width / 2;
    Vec2 centre = p.pose.apply({0, -(p.half_width - reach + lateral_extent)});
    group.push_back({cls, {SE2(centre, wrap_angle(p.pose.heading + yaw)), length, width}, height});
  };
  switch (rng.choose({0.45, 0.3, 0.25})) {
    case 0: {  // a tapered row of cones
      int cones = int(rng.integer(3, 5));
      double spacing = rng.uniform(2.5, 4.0);
      for (int i = 0; i < cones; ++i)
        at_edge(s + i * spacing, 0.4, 0.4, 0.7, intrusion * (i + 1) / cones, AgentClass::traffic_cone, 0);
      break;
    }
    case 1: at_edge(s, rng.uniform(1.5, 2.5), rng.uniform(0.4, 0.6), rng.uniform(0.9, 1.1), intrusion, AgentClass::barrier, 0); break;
    default: {
      double size = rng.uniform(0.5, 1.2);
      at_edge(s, size, size * rng.uniform(0.6, 1.0), rng.uniform(0.5, 1.2), intrusion, AgentClass::generic_object,
              rng.uniform(-0.5, 0.5));
    }
  }
  return group;
}

void place_objects(const Map& map, const std::vector<const Lane*>& lanes, const StaticPlacement& config, Rng& rng,
                   std::vector<StaticActor>& placed) {
  for (const Lane* lane : lanes) {
    double length = lane->baseline.length();
    for (int n = count_for(length, config.objects_per_km, rng); n > 0; --n) {
      if (length < 2 * kObjectEndClearance + 15) break;
      double s = rng.uniform(kObjectEndClearance, length - kObjectEndClearance - 15);
      // Without a same-direction lane to the left, the ego (2.3 m wide, 0.6 m clearance) must get
      // past inside its own lane.
      double reach = config.max_intrusion;
      if (lane->left_neighbor == kNoId) reach = std::min(reach, 2 * lane_point(*lane, s).half_width - 2.95);
      if (reach < 0.1) continue;
      auto group = draw_object_group(*lane, s, rng.uniform(0.1, reach), rng);
      bool ok = std::all_of(group.begin(), group.end(), [&](const StaticActor& a) {
        return !overlaps_any(a.box, placed, kObjectSpacing) &&
               !touches_layer(map, a.box, {MapLayer::intersection, MapLayer::crosswalk});
      });
      if (ok) placed.insert(placed.end(), group.begin(), group.end());
    }
  }
}

}  // namespace

void read_config(ConfigReader& r, StaticPlacement& c) {
  r.get("parked_per_km", c.parked_per_km, 0.0, 100.0);
  r.get("carpark_fill", c.carpark_fill, 0.0, 1.0);
  r.get("objects_per_km", c.objects_per_km, 0.0, 50.0);
  r.get("max_intrusion", c.max_intrusion, 0.0, 1.0);
  r.finish();
}

std::vector<StaticActor> place_static_actors(const LaneGraph& graph, const StaticPlacement& config, Rng& rng) {
  const Map& map = graph.map();
  std::vector<const Lane*> rightmost;
  for (MapId id : graph.live_lanes())
    if (map.lane(id)->right_neighbor == kNoId) rightmost.push_back(map.lane(id));
  std::vector<StaticActor> placed;
  park_at_kerbs(map, rightmost, config, rng, placed);
  park_in_carparks(map, config, rng, placed);
  place_objects(map, rightmost, config, rng, placed);
  return placed;
}

}  // namespace sgdrive
