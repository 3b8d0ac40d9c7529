#include "simworld/expert.h"

#include <algorithm>
#include <cmath>

#include "geometry/geos.h"
#include "scene/ego_vehicle.h"

namespace sgdrive {
namespace {

// PDM-Closed looks 30 route blocks ahead (docs/reference/navsim.md §9); one more keeps the window full.
constexpr size_t kRouteBlocksAhead = 31;
constexpr double kMaxNudge = 1.2;            // m, sideways around static objects
constexpr double kMaxCurvature = 0.2;        // 1/m, tighter than any junction turn
// Steering-rate limit expressed as the yaw acceleration it may cause (v * dkappa/dt), rad/s^2,
// about half of NAVSIM's 1.93 bound (docs/reference/navsim.md §5 C).
constexpr double kMaxSteeringYawAccel = 1.0;
constexpr double kJerkUp = 2.0;              // m/s^3, easing onto the throttle
constexpr double kJerkRelease = 8.0;         // m/s^3, letting off the brake
constexpr double kJerkDown = 5.0;            // m/s^3, ordinary braking onset
constexpr double kStopLineClearance = 1.0;   // m, front bumper to the stop line when standing
// Left turns: extra inset per unit curvature for the scorer's tracker lag (m^2), and its cap (m).
constexpr double kTrackerLagArea = 9.0;
constexpr double kMaxLeftTurnInset = 2.0;

double draw(Rng& rng, double lo, double hi) { return rng.uniform(lo, hi); }

// NAVSIM cuts a route where a roadblock connector overlaps an earlier one by more than 1 m²
// (docs/reference/navsim.md §9 "Route correction").
constexpr double kLoopOverlap = 1.0;  // m²

std::set<std::pair<MapId, MapId>> overlapping_connector_pairs(const Map& map) {
  std::set<std::pair<MapId, MapId>> pairs;
  const auto& groups = map.roadblock_connectors;
  for (size_t i = 0; i < groups.size(); ++i) {
    Geometry a = Geometry::polygon(groups[i].polygon);
    for (size_t j = i + 1; j < groups.size(); ++j) {
      if (groups[j].intersection_id != groups[i].intersection_id) continue;
      if (a.intersection(Geometry::polygon(groups[j].polygon)).area() <= kLoopOverlap) continue;
      pairs.insert({groups[i].id, groups[j].id});
      pairs.insert({groups[j].id, groups[i].id});
    }
  }
  return pairs;
}

}  // namespace

void read_config(ConfigReader& r, ExpertConfig& c) {
  r.get("speed_factor_min", c.speed_factor_min, 0.3, 1.3);
  r.get("speed_factor_max", c.speed_factor_max, c.speed_factor_min, 1.3);
  r.get("time_headway_min", c.time_headway_min, 0.8, 4.0);
  r.get("time_headway_max", c.time_headway_max, c.time_headway_min, 4.0);
  r.get("min_gap_min", c.min_gap_min, 1.5, 8.0);
  r.get("min_gap_max", c.min_gap_max, c.min_gap_min, 8.0);
  r.get("max_accel_min", c.max_accel_min, 0.3, 2.3);
  r.get("max_accel_max", c.max_accel_max, c.max_accel_min, 2.3);
  r.get("comfort_decel_min", c.comfort_decel_min, 0.8, 3.5);
  r.get("comfort_decel_max", c.comfort_decel_max, c.comfort_decel_min, 3.5);
  r.get("lateral_accel_min", c.lateral_accel_min, 0.5, 3.5);
  r.get("lateral_accel_max", c.lateral_accel_max, c.lateral_accel_min, 3.5);
  r.get("straight_weight", c.straight_weight, 0.0, 100.0);
  r.finish();
}

Expert::Expert(const ExpertConfig& config, Rng rng) : config_(config), rng_(rng) {
  style_.speed_factor = draw(rng_, config.speed_factor_min, config.speed_factor_max);
  style_.time_headway = draw(rng_, config.time_headway_min, config.time_headway_max);
  style_.min_gap = draw(rng_, config.min_gap_min, config.min_gap_max);
  style_.max_accel = draw(rng_, config.max_accel_min, config.max_accel_max);
  style_.comfort_decel = draw(rng_, config.comfort_decel_min, config.comfort_decel_max);
  style_.lateral_accel = draw(rng_, config.lateral_accel_min, config.lateral_accel_max);
  style_.accel_exponent = 10;    // PDM-Closed's IDM exponent: full throttle until near the limit
  style_.max_decel = 5.0;        // below NAVSIM's lon. accel. bound of -4.05 once smoothed
  style_.corridor_margin = 0.45;  // a wider berth than NPCs: the ego's log must be collision-free
}

void Expert::start(Driver& ego, const LaneGraph& graph, MapId lane, double s) {
  ego.cls = AgentClass::vehicle;
  ego.length = ego_vehicle::kLength, ego.width = ego_vehicle::kWidth, ego.height = ego_vehicle::kHeight;
  ego.front = ego_vehicle::kFrontLength, ego.rear = ego_vehicle::kRearLength;
  ego.style = style_;
  ego.path = LanePath(graph, {lane, false});
  ego.lateral = LateralProfile(0);
  ego.s = s, ego.v = 0, ego.a = 0;
  ego.pose = offset_pose(ego.path, ego.lateral, s);
  current_block_ = graph.block({lane, false});
  overlapping_connectors_ = overlapping_connector_pairs(graph.map());
  for (const auto& c : graph.map().lane_connectors)
    if (c.entry_lane == lane) {
      previous_block_ = c.roadblock_connector_id;
      break;
    }
  extend_route(ego);
}

void Expert::extend_route(Driver& ego) {
  size_t index = ego.path.element_index(ego.s);
  if (index > 0) {
    double removed = ego.path.trim_before(ego.path.elements()[index].s0 + 1e-6);
    ego.s -= removed;
    ego.lateral.shift(removed);
  }
  while (ego.path.elements().size() < kRouteBlocksAhead + 1)
    if (!ego.path.append_random(rng_, config_.straight_weight)) break;
  MapId block = ego.path.graph().block(ego.path.elements().front().node);
  if (block != current_block_) previous_block_ = current_block_, current_block_ = block;
}

// The random walk may come back to a road or a junction within the route window; a logged route
// does not (NAVSIM cuts such loops), and a centerline passing the same place twice would make
// the scorer's progress projection (docs/reference/navsim.md §5 EP) jump to the later pass.
std::vector<MapId> Expert::route(const Driver& ego) const {
  std::vector<MapId> ids;
  auto closes_loop = [&](MapId block) {
    return std::any_of(ids.begin(), ids.end(),
                       [&](MapId id) { return id == block || overlapping_connectors_.count({id, block}) > 0; });
  };
  if (previous_block_ != kNoId) ids.push_back(previous_block_);
  for (size_t i = ego.path.element_index(ego.s); i < ego.path.elements().size(); ++i) {
    MapId block = ego.path.graph().block(ego.path.elements()[i].node);
    if (!ids.empty() && ids.back() == block) continue;
    if (closes_loop(block)) break;
    ids.push_back(block);
  }
  return ids;
}

EgoStatus Expert::status(const Driver& ego) const {
  return {ego.pose, {ego.v, 0.0}, {ego.a, ego.v * ego.v * curvature_}};
}

namespace {

// The acceleration the situation asks for, before the jerk limits: IDM behind the leader, the
// curve and speed-limit profile ahead, and the stop line when refused at a junction.
double wanted_acceleration(const Driver& ego, const DriverView& view, bool refused) {
  const DriverStyle& st = ego.style;
  SpeedAdvice advice = speed_advice(ego);
  double v = ego.v, v0 = advice.speed;
  const Leader& l = view.leader;
  double a = leader_acceleration(ego, view, refused, v0);
  // IDM brakes very hard for something that appears close ahead; brake beyond the comfortable
  // deceleration only as hard as stopping behind it requires.
  if (l.body >= 0) {
    double lead = std::max(l.speed, 0.0);
    double needed = std::max(0.0, v * v - lead * lead) / (2 * std::max(l.gap - 1.0, 0.1));
    a = std::max(a, -std::max(1.3 * needed, st.comfort_decel));
  }
  if (advice.braking > 0) a = std::min(a, -advice.braking);
  if (refused) {
    // Stop at the line: IDM, but never braking much harder than the constant deceleration that
    // stops exactly there (IDM over-brakes when a light changes while we are close).
    double gap = std::max(view.request->distance - 0.5, 0.0);
    double a_stop = idm_acceleration(st, v, v0, gap, 0, kStopLineClearance);
    double needed = v * v / (2 * std::max(gap - kStopLineClearance, 0.1));
    if (needed < st.max_decel) a_stop = std::max(a_stop, -1.15 * needed);
    a = std::min(a, a_stop);
  }
  return a;
}

// Jerk limits: gentle onto the throttle, quick off the brake, firm onto it, and no limit that
// delays an urgent stop.
double limit_jerk(double wanted, double current, const DriverStyle& st) {
  bool urgent = wanted < -1.5 * st.comfort_decel;
  double up = current < 0 ? kJerkRelease : kJerkUp, down = urgent ? 10 * kJerkDown : kJerkDown;
  return std::clamp(std::clamp(wanted, current - down * kStepSeconds, current + up * kStepSeconds), -st.max_decel, st.max_accel);
}

// NAVSIM's TTC (docs/reference/navsim.md §5) moves the footprint straight along the heading at constant speed,
// 0, 0.3, 0.6 and 0.9 s ahead, and fails on any actor it meets that is not behind the rear axle.
// In a turn that projection sweeps across the neighbouring lanes, so a confident human who would
// crowd a car turning beside, ahead of or towards it holds back instead: the expert checks the
// same projection, with a margin, from the poses it will reach along its path in the next
// seconds at its current speed, against every body moved as it will move: drivers along their
// own paths at their speed (a car turning across the ego's nose), the others at their velocity.
constexpr double kProjectionHorizons[] = {0.3, 0.6, 0.9};  // s (docs/reference/navsim.md §5 TTC)
constexpr double kLookAheadTimes[] = {0.0, 0.5, 1.0, 1.5};  // s, when the ego gets there
constexpr double kProjectionMargin = 0.3;                   // m around the ego's box
constexpr double kBehindAngle = 5 * M_PI / 6;               // the scorer's "behind" (§5)

// Whether the projection from `pose` (rear axle at speed v, `after` seconds from now) is clear.
bool projection_clear(const Driver& ego, const SE2& pose, double v, double after, const TrafficScene& scene,
                      const std::vector<Driver>& drivers) {
  OrientedBox own = ego.box_at(pose);
  own.length += 2 * kProjectionMargin, own.width += 2 * kProjectionMargin;
  Vec2 forward = unit(pose.heading), c = own.center.position();
  double reach = v * (after + kProjectionHorizons[2]) + own.length + 6.0;  // + the largest half body
  Bounds area{c.x - reach, c.y - reach, c.x + reach, c.y + reach};
  std::vector<int> near;
  scene.grid.query(area, near);
  for (int index : near) {
    const Body& body = scene.bodies[size_t(index)];
    if (body.owner == ego.id) continue;
    for (double dt : kProjectionHorizons) {
      OrientedBox moved = own, other = body.box;
      moved.center = SE2(c + forward * (v * dt), own.center.heading);
      double ahead = after + dt;
      if (body.owner >= 0) {
        const Driver& d = drivers[size_t(body.owner)];
        other = d.box_at(offset_pose(d.path, d.lateral, std::min(d.s + d.v * ahead, d.path.length())));
      } else if (body.extrapolate) {
        other.center = SE2(body.box.center.position() + body.velocity * ahead, body.box.center.heading);
      }
      if (!moved.overlaps(other)) continue;
      Vec2 offset = other.center.position() - pose.position();
      if (std::abs(wrap_angle(std::atan2(offset.y, offset.x) - pose.heading)) <= kBehindAngle) return false;
    }
  }
  return true;
}

// Whether the projections from the poses reached at speed v along the path are all clear.
bool projection_clear_at(const Driver& ego, double v, const TrafficScene& scene, const std::vector<Driver>& drivers) {
  for (double after : kLookAheadTimes) {
    SE2 pose = after == 0 ? ego.pose : offset_pose(ego.path, ego.lateral, ego.s + v * after);
    if (!projection_clear(ego, pose, v, after, scene, drivers)) return false;
  }
  return true;
}

// Caps the wanted acceleration so the TTC projection stays clear: no throttle into a blocked
// projection, else slowing within kProjectionResponse to the highest of a few lower speeds that
// clears it (a car crowding the ego's nose is let ahead).
constexpr double kProjectionSpeedFactors[] = {0.85, 0.7, 0.55, 0.4, 0.25};
constexpr double kProjectionResponse = 1.0;  // s
double projection_limit(const Driver& ego, double wanted, const TrafficScene& scene,
                        const std::vector<Driver>& drivers) {
  if (ego.v <= 0) return wanted;
  if (wanted > 0 && !projection_clear_at(ego, ego.v + wanted * kProjectionResponse, scene, drivers)) wanted = 0;
  if (projection_clear_at(ego, ego.v, scene, drivers)) return wanted;
  double target = 0;
  for (double f : kProjectionSpeedFactors)
    if (projection_clear_at(ego, f * ego.v, scene, drivers)) {
      target = f * ego.v;
      break;
    }
  return std::min(wanted, std::max((target - ego.v) / kProjectionResponse, -ego.style.max_decel));
}

}  // namespace

void Expert::decide(Driver& ego, const DriverView& view, const JunctionManager& junctions, const TrafficScene& scene,
                    const std::vector<Driver>& drivers) {
  bool refused = view.request && junctions.refused(ego.id, view.request->connector);
  double wanted = projection_limit(ego, wanted_acceleration(ego, view, refused), scene, drivers);
  ego.a = limit_jerk(wanted, ego.a, ego.style);
  if (ego.v <= 0 && ego.a < 0) ego.a = 0;  // standing: the brake holds, no negative creep

  const Leader& l = view.leader;
  if (ego.lateral.settled(ego.s)) ego.changing_lane = false;
  bool static_ahead = l.body >= 0 && scene.bodies[size_t(l.body)].is_static;
  if (!static_ahead || plan_nudge(ego, view, scene, kMaxNudge)) return;
  if (l.gap < 15 && ego.blocked_time > 3.0 && ego.lateral.settled(ego.s)) try_lane_change(ego, scene);
}

bool Expert::try_lane_change(Driver& ego, const TrafficScene& scene) {
  const PathElement& e = ego.path.element_at(ego.s);
  if (e.node.is_connector) return false;
  const Lane* lane = scene.map.lane(e.node.id);
  const auto& old = ego.path.elements();
  size_t index = ego.path.element_index(ego.s);
  for (MapId side : {lane->left_neighbor, lane->right_neighbor}) {
    if (side == kNoId || !scene.graph.live({side, false})) continue;
    // Follow the same route blocks from the new lane as long as the lane graph allows.
    LanePath target(scene.graph, {side, false});
    for (size_t i = index + 1; i < old.size(); ++i) {
      MapId block = scene.graph.block(old[i].node);
      std::vector<LaneGraphNode> next = scene.graph.successors(target.back().node);
      auto it = std::find_if(next.begin(), next.end(), [&](LaneGraphNode n) { return scene.graph.block(n) == block; });
      if (it == next.end()) break;
      target.append(*it);
    }
    double s_target = target.project_near(ego.pose.position(), 0, target.elements()[0].s1).s;
    if (target.elements()[0].s1 - s_target < 40 || !lane_change_clear(ego, target, s_target, scene)) continue;
    start_lane_change(ego, std::move(target), s_target);
    extend_route(ego);
    return true;
  }
  return false;
}

void Expert::advance(Driver& ego) {
  double v = ego.v;
  // Lateral: curvature feed-forward from the path ahead plus heading and offset feedback,
  // critically damped over a distance growing with speed; then the steering-rate limit.
  PolylineProjection pr = ego.path.project_near(ego.pose.position(), ego.s - 3, ego.s + 3);
  double s = pr.s;
  // On a curve of radius R a rear axle on the lane centre swings the outer front corner
  // lf^2 / (2R) wide. Right turns track lf^2 / (4R) inside, centring the body's sweep between
  // the kerb corner and the oncoming lanes. Left turns keep further in: their inside is junction
  // or oncoming road, their outside the exit road's kerb, and NAVSIM's tracker, starting every
  // scene with straight wheels (docs/reference/navsim.md §3.4), runs wide of a logged turn by about the
  // steering it must build up (~1.3 m at R = 10 m); so they centre the front corners and add a
  // margin for that lag: in junction turns only (on a road's own bends it would pull the rear axle
  // into the neighbouring lane), fading as the nose reaches the straight exit so the body
  // is back on the lane centre before its rear corner passes the junction mouth.
  double kappa = ego.path.curvature_at(s);
  double lag = ego.path.element_at(s).node.is_connector ? kTrackerLagArea : 0.0;
  double kappa_lag = std::min(kappa, ego.path.curvature_at(s + ego.front));
  double inside = kappa > 0 ? std::min(kappa * ego.front * ego.front / 2 + std::max(kappa_lag, 0.0) * lag, kMaxLeftTurnInset)
                            : kappa * ego.front * ego.front / 4;
  double error = pr.lateral - ego.lateral.offset_at(s) - inside;
  double heading_error = wrap_angle(ego.pose.heading - ego.path.heading_at(s) - std::atan(ego.lateral.slope_at(s)));
  double preview = std::clamp(v * 0.25, 0.3, 3.0);
  double feed_forward = ego.path.curvature_at(s + preview) + ego.lateral.curvature_at(s + preview);
  double settle = std::max(4.0, 0.8 * v);
  double command = feed_forward - 2 / settle * std::sin(heading_error) - error / (settle * settle);
  double rate = kMaxSteeringYawAccel / std::max(v, 2.0) * kStepSeconds;
  curvature_ = std::clamp(std::clamp(command, curvature_ - rate, curvature_ + rate), -kMaxCurvature, kMaxCurvature);

  double v_new = std::max(0.0, v + ego.a * kStepSeconds);
  if (v_new == 0 && v > 0) ego.a = -v / kStepSeconds;  // stopped within the step
  double travelled = (v + v_new) / 2 * kStepSeconds;
  double turn = curvature_ * travelled;
  double h = ego.pose.heading;
  ego.pose = {ego.pose.position() + unit(h + turn / 2) * travelled, wrap_angle(h + turn)};
  ego.v = v_new;
  ego.s = ego.path.project_near(ego.pose.position(), s - 1, s + travelled + 3).s;
  ego.blocked_time = ego.v < 0.1 ? ego.blocked_time + kStepSeconds : 0;
  extend_route(ego);
}

}  // namespace sgdrive
