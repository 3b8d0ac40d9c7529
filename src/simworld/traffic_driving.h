// What every driver of the world does, NPC vehicles, cyclists and the ego expert alike: follow a
// lane path, sense its corridor, ask intersections for the right of way, choose an IDM
// acceleration, nudge around static objects and change lanes when the target lane is free.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "geometry/box.h"
#include "scene/map.h"
#include "simworld/traffic_bodies.h"
#include "simworld/traffic_junctions.h"
#include "simworld/traffic_lights.h"
#include "simworld/traffic_path.h"

namespace sgdrive {

constexpr double kStepSeconds = 0.1;  // 10 Hz simulation (docs/reference/simworld.md §4)

struct DriverStyle {
  double speed_factor = 1.0;     // desired speed relative to the speed limit
  double max_speed = 1e9;        // cap on the desired speed (cyclists), m/s
  double time_headway = 1.5;     // IDM T, s
  double min_gap = 2.0;          // IDM s0, m
  double max_accel = 1.5;        // IDM a, m/s^2
  double accel_exponent = 4;     // IDM delta: higher holds the acceleration closer to v0
  double comfort_decel = 2.0;    // IDM b, m/s^2
  double max_decel = 7.0;        // emergency braking, m/s^2
  double lateral_accel = 2.5;    // curve speed: v^2 kappa <= this, m/s^2
  double corridor_margin = 0.3;  // clearance each side of the body in the sensed corridor, m
};

// A path follower. The reference point is the box centre for NPCs and the rear axle for the ego;
// `front` and `rear` are its distances to the bumpers.
struct Driver {
  int id = 0;
  std::string token;
  AgentClass cls = AgentClass::vehicle;
  double length = 4.5, width = 1.8, height = 1.5;
  double front = 2.25, rear = 2.25;
  DriverStyle style;
  double base_offset = 0;  // lateral offset when nothing is avoided (cyclists keep to the kerb)

  LanePath path;
  LateralProfile lateral;
  double s = 0, v = 0, a = 0;
  SE2 pose;  // reference point, world frame

  double stopped_time = 0;   // standing at a stop point
  double blocked_time = 0;   // standing still for any reason
  bool changing_lane = false;

  OrientedBox box() const { return box_at(pose); }
  OrientedBox box_at(const SE2& reference) const {
    return {SE2(reference.apply({(front - rear) / 2, 0}), reference.heading), length, width};
  }
  Vec2 velocity() const { return unit(pose.heading) * v; }
};

// The shared, read-only state of one step.
struct TrafficScene {
  const Map& map;
  const LaneGraph& graph;
  const TrafficLights& lights;
  const JunctionRules& rules;
  const std::vector<Body>& bodies;
  const BodyGrid& grid;
  double t = 0;
};

// The world pose of a path point shifted by the lateral profile.
SE2 offset_pose(const LanePath& path, const LateralProfile& lateral, double s);

// Everything a driver senses in one step.
struct DriverView {
  std::vector<CorridorHit> hits;  // in its corridor from its front to the look-ahead
  Leader leader;
  std::optional<JunctionRequest> request;  // the next connector ahead, once within reach
  std::vector<MapId> occupied;             // connectors its body is on (or past the stop point of)
};

double lookahead_distance(const Driver& d);
DriverView sense(const Driver& d, const TrafficScene& scene);

// IDM (Treiber): free-road term and interaction with a leader at `gap` moving at `lead_speed`.
double idm_acceleration(const DriverStyle& style, double v, double v0, double gap, double lead_speed, double min_gap);
double idm_free(const DriverStyle& style, double v, double v0);

// IDM behind the view's leader, or the free-road term. A driver refused at a junction minds only
// what lies before its stop point (it stops there anyway); bodies moving toward the driver count
// as standing; a leader only grazing the clearance margin gets at most comfortable braking.
double leader_acceleration(const Driver& d, const DriverView& view, bool refused, double v0);

// The speed the road allows: the speed limit times the style factor, and the curve speed
// (lateral acceleration and yaw-rate caps). `speed` is what the driver may go now so that it can
// slow down for everything ahead at a fraction of its comfortable deceleration; `braking` is
// the deceleration needed to get there when it is going faster (0 when it need not brake; IDM's
// free-road term alone brakes too softly for a curve).
struct SpeedAdvice {
  double speed = 0, braking = 0;
};
SpeedAdvice speed_advice(const Driver& d);

// Plans a lateral detour around the static bodies first in the corridor when the shifted
// corridor is free and stays on the driver's own road (no oncoming lanes). Returns true when a
// detour was planned.
bool plan_nudge(Driver& d, const DriverView& view, const TrafficScene& scene, double max_shift);

// Whether `d` could move onto `target` (its reference point projected at s_target) without
// cutting anyone off.
bool lane_change_clear(const Driver& d, const LanePath& target, double s_target, const TrafficScene& scene);

// Switches `d` onto the neighbouring lane's path with a smooth lateral transition.
void start_lane_change(Driver& d, LanePath target, double s_target);

}  // namespace sgdrive
