#include "metrics/pdm_closed.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <set>

#include "common/error.h"
#include "metrics/epdms_scorer.h"
#include "metrics/pdm_score.h"
#include "metrics/progress.h"
#include "metrics/resample.h"
#include "metrics/scorer.h"
#include "metrics/simulate.h"
#include "scene/ego_vehicle.h"

namespace sgdrive {

namespace {

constexpr double kStepS = 0.1;
constexpr int64_t kStepUs = 100000;
constexpr int kSteps = kPdmClosedStates - 1;  // 50 IDM updates, 0.1 s each

// docs/reference/navsim.md §9 "Proposals".
constexpr std::array<double, 3> kLateralOffsets = {0.0, -1.0, 1.0};
constexpr std::array<double, 5> kSpeedFractions = {0.2, 0.4, 0.6, 0.8, 1.0};
constexpr double kIdmMinGap = 1.0;        // s0, m
constexpr double kIdmHeadway = 1.5;       // T, s
constexpr double kIdmAccel = 1.5;         // a, m/s²
constexpr double kIdmDecel = 3.0;         // b, m/s²
constexpr double kIdmExponent = 10;
constexpr int kLeaderUpdateEvery = 2;     // leader search on even step indices only
constexpr double kFallbackSpeedLimit = 15;  // m/s, when the starting lane has none

// docs/reference/navsim.md §9 "PDM-Closed's own forecast".
constexpr double kForecastRadius = 100;
constexpr int kForecastEvery = 2;         // one map per 0.2 s
constexpr std::array<int, 4> kClassCaps = {50, 25, 10, 50};  // vehicles, pedestrians, bicycles, static

int class_cap_slot(AgentClass cls) {
  switch (cls) {
    case AgentClass::vehicle: return 0;
    case AgentClass::pedestrian: return 1;
    case AgentClass::bicycle: return 2;
    default: return 3;
  }
}

// An IDM leader; the zero value is the step-0 entry that step 1 reuses (the −3 m/s² quirk, §9).
struct Leader {
  double progress = 0;   // x_lead
  double speed = 0;      // v_lead
  double rear_gap = 0;   // l_rear
};

double idm_acceleration(double v, double x, double target_speed, const Leader& leader) {
  double desired_gap = kIdmMinGap + v * kIdmHeadway + v * (v - leader.speed) / (2 * std::sqrt(kIdmAccel * kIdmDecel));
  double gap = std::max(leader.progress - x - leader.rear_gap, kIdmMinGap);
  double acc = kIdmAccel * (1 - std::pow(v / target_speed, kIdmExponent) - std::pow(desired_gap / gap, 2));
  return std::clamp(acc, -kIdmDecel, kIdmAccel);
}

// The driving corridor of one path (§9 "Leaders"): the path from the ego's starting progress to
// the distance the fastest policy covers in 5 s, buffered by half the ego width with square caps.
// PDM-Closed builds it once per path, at the start, for all 50 steps. `reach` holds each corridor
// segment's box grown by half the ego width·√2 (square caps) and a centimetre for GEOS's
// rounding: a forecast entry whose bounds miss all of them cannot intersect the corridor, and
// most have nothing near, so buffering and intersecting are skipped for them. The shape is
// prepared (GEOS indexes its edges once): every step's entries are tested against it.
struct Corridor {
  PreparedGeometry shape;
  std::vector<Bounds> reach;
};

Corridor driving_corridor(const DiscretePath& path, double start, double max_target_speed) {
  const std::vector<Vec2> line = path.substring(start, start + max_target_speed * kSteps * kStepS);
  const double grow = ego_vehicle::kWidth / 2 * std::sqrt(2.0) + 0.01;
  std::vector<Bounds> reach;
  for (size_t i = 0; i < line.size(); ++i) {
    Bounds segment = bounds_of({line[i > 0 ? i - 1 : 0], line[i]});
    segment.extend(Vec2(segment.min_x - grow, segment.min_y - grow));
    segment.extend(Vec2(segment.max_x + grow, segment.max_y + grow));
    reach.push_back(segment);
  }
  Geometry shape = (line.size() > 1 ? Geometry::linestring(line) : Geometry::point(line[0]))
                       .buffer(ego_vehicle::kWidth / 2, CapStyle::square);
  return {PreparedGeometry(std::move(shape)), std::move(reach)};
}

// A forecast entry in the corridor at one step, with its polygon and the progress of its
// centroid on the path.
struct CorridorEntry {
  size_t index;
  Geometry polygon;
  double progress;
};

// The entries of one forecast step that intersect the corridor, in map order, except the red
// lights on the initial-collision list. NAVSIM finds them once per path and step and shares them
// among the path's five policies; so does this.
std::vector<CorridorEntry> corridor_entries(const DiscretePath& path, const Corridor& corridor,
                                            const OccupancyMap& map, const std::set<MapId>& collided_lights) {
  std::vector<CorridorEntry> entries;
  for (size_t i = 0; i < map.size(); ++i) {
    if (map.is_red_light(i) &&
        collided_lights.count(map.red_lights()[i - map.objects().size()].lane_connector_id))
      continue;
    const Bounds& box = map.bounds(i);
    if (std::none_of(corridor.reach.begin(), corridor.reach.end(), [&](const Bounds& r) { return r.intersects(box); }))
      continue;
    Geometry polygon = map.polygon(i);
    if (!corridor.shape.intersects(polygon)) continue;
    const double progress = path.line().project(polygon.centroid()).s;
    entries.push_back({i, std::move(polygon), progress});
  }
  return entries;
}

// The nearest corridor entry ahead of `progress` (§9 "Leaders"), else the path's end.
Leader find_leader(const DiscretePath& path, double progress, const SE2& pose,
                   const std::vector<CorridorEntry>& entries, const OccupancyMap& map) {
  bool found = false;
  Leader best{path.length(), 0, ego_vehicle::kHalfLength};
  double best_distance = 0;
  const Quad footprint = ego_vehicle::footprint(pose).corners();
  std::optional<Geometry> footprint_polygon;  // built only when a red light is ahead
  for (const CorridorEntry& entry : entries) {
    if (entry.progress <= progress) continue;
    double distance = 0;
    if (map.is_red_light(entry.index)) {
      if (!footprint_polygon) footprint_polygon = Geometry::quad(footprint);
      distance = footprint_polygon->distance(entry.polygon);
    } else {
      distance = quad_distance(footprint, map.corners(entry.index));  // GEOS's distance, bit for bit
    }
    if (found && distance >= best_distance) continue;
    found = true;
    best_distance = distance;
    double speed = 0;  // static objects and red lights
    if (!map.is_red_light(entry.index) && is_dynamic(map.objects()[entry.index].cls)) {
      const WorldObject& o = map.objects()[entry.index];
      speed = o.velocity.norm() * std::cos(wrap_angle(o.box.center.heading - pose.heading));
    }
    best = {progress + distance, speed, 0};
  }
  return best;
}

EgoState path_state(const DiscretePath& path, double x, int64_t time_us) {
  SE2 pose = path.interpolate(x);
  EgoState s;
  s.x = pose.x;
  s.y = pose.y;
  s.heading = pose.heading;
  s.time_us = time_us;
  return s;
}

// One IDM proposal: 51 unsimulated states along `path` (§9 "Proposals", "Leader search");
// `entries[step]` are the corridor's entries at the even steps.
std::vector<EgoState> idm_proposal(const DiscretePath& path, double target_speed, double start, const EgoState& ego,
                                   const std::vector<std::vector<CorridorEntry>>& entries, const Observation& forecast) {
  double x = start;
  double v = ego.vx;
  std::vector<EgoState> states{path_state(path, x, ego.time_us)};
  Leader leader;  // zero-initialised step-0 entry
  for (int step = 1; step <= kSteps; ++step) {
    if (step % kLeaderUpdateEvery == 0) {
      const EgoState& prev = states.back();
      leader = find_leader(path, x, SE2(prev.x, prev.y, prev.heading), entries[step], forecast.steps[step]);
    }
    double acc = idm_acceleration(v, x, target_speed, leader);
    x += kStepS * v;
    v += kStepS * acc;  // explicit Euler, v not clamped at 0 (§9)
    states.push_back(path_state(path, x, ego.time_us + step * kStepUs));
  }
  return states;
}

// PDM-Closed's own scorer (§9): v1.1's PDM score of each proposal, EP normalised by the best
// masked progress among the 15 (§5 EP).
std::vector<double> pdms_proposal_scores(const PdmClosedProposals& proposals, const MetricCache& cache) {
  std::vector<PdmEvaluation> evaluated;
  double best_progress = 0;
  for (size_t i = 0; i < proposals.simulated.size(); ++i) {
    evaluated.push_back(evaluate_pdm(proposals.simulated[i], proposals.geometry[i], cache));
    best_progress = std::max(best_progress, evaluated.back().masked_progress());
  }
  std::vector<double> scores;
  for (PdmEvaluation& e : evaluated) {
    PdmSubScores& s = e.sub;
    s.ego_progress = ego_progress_score(e.masked_progress(), best_progress, s.no_collision * s.drivable_area);
    scores.push_back(pdm_score(s));
  }
  return scores;
}

// NAVSIM v2's planner scores with the v2 scorer's defaults (§6, §9): NC·DAC·DDC·TLC·(5 EP + 5 TTC +
// 2 LK + 2 HC)/14, without a history (HC = 1), EP normalised among the 15.
std::vector<double> epdms_proposal_scores(const PdmClosedProposals& proposals, const MetricCache& cache) {
  std::vector<EpdmsEvaluation> evaluated;
  double best_masked = 0;
  for (size_t i = 0; i < proposals.simulated.size(); ++i) {
    evaluated.push_back(evaluate_epdms(proposals.simulated[i], proposals.geometry[i], cache, {}));
    best_masked = std::max(best_masked, evaluated.back().masked_progress());
  }
  std::vector<double> scores;
  for (EpdmsEvaluation& e : evaluated) {
    e.sub.ego_progress = ego_progress_score_v2(e.raw_progress, best_masked);
    scores.push_back(epdms_pdm_score(e.sub));
  }
  return scores;
}

}  // namespace

PdmClosedInput pdm_closed_input(const Scene& scene, const MetricCache& cache) {
  require(scene.map != nullptr, "scene {}: PDM-Closed needs the scene's map", scene.metadata.token);
  const Map& map = *scene.map;
  const Frame& frame = scene.current();
  PdmClosedInput input;
  input.ego = logged_ego_state(cache.ego, frame.timestamp_us);
  input.objects = world_objects(frame);
  const LaneGraphNode start = cache.starting_lane;
  if (start.id != kNoId) {
    const double limit =
        start.is_connector ? map.lane_connector(start.id)->speed_limit_mps : map.lane(start.id)->speed_limit_mps;
    input.speed_limit_mps = limit > 0 ? limit : kFallbackSpeedLimit;
  }
  for (MapId id : red_lane_connectors(frame))
    if (cache.route_lanes.contains(id, true)) input.red_lights.emplace_back(id, map.lane_connector(id)->polygon);
  return input;
}

Observation pdm_closed_forecast(const PdmClosedInput& input) {
  SE2 ego_pose(input.ego.x, input.ego.y, input.ego.heading);
  OrientedBox ego_box = ego_vehicle::footprint(ego_pose);
  const Quad footprint = ego_box.corners();
  Vec2 center = ego_box.center.position();

  // Nearest first, capped per class, initial collisions left out.
  std::vector<const WorldObject*> near;
  for (const WorldObject& o : input.objects)
    if (distance(o.box.center.position(), center) <= kForecastRadius) near.push_back(&o);
  std::stable_sort(near.begin(), near.end(), [&](const WorldObject* a, const WorldObject* b) {
    return distance(a->box.center.position(), center) < distance(b->box.center.position(), center);
  });
  std::array<int, 4> taken{};
  std::vector<WorldObject> kept;
  for (const WorldObject* o : near) {
    int slot = class_cap_slot(o->cls);
    if (taken[slot] >= kClassCaps[slot]) continue;
    ++taken[slot];
    if (quads_intersect(footprint, o->box.corners())) continue;
    kept.push_back(*o);
  }
  const std::vector<OccupancyMap::RedLight>& lights = input.red_lights;

  Observation forecast;
  for (int step = 0; step < kPdmClosedStates; ++step) {
    double t = (step / kForecastEvery) * kForecastEvery * kStepS;
    std::vector<WorldObject> moved = kept;
    for (WorldObject& o : moved) {
      if (!is_dynamic(o.cls)) continue;
      // Driving backwards (heading and velocity π/2 or more apart): moves along heading + π.
      const bool forward = std::abs(wrap_angle(o.box.center.heading - std::atan2(o.velocity.y, o.velocity.x))) < M_PI / 2;
      const Vec2 direction = unit(o.box.center.heading) * (forward ? 1.0 : -1.0);
      o.box.center = SE2(o.box.center.position() + direction * (o.velocity.norm() * t), o.box.center.heading);
    }
    forecast.steps.emplace_back(std::move(moved), lights);
  }
  return forecast;
}

std::vector<std::vector<EgoState>> pdm_closed_proposals(const PdmClosedInput& input, const DiscretePath& centerline,
                                                        const Observation& forecast) {
  require(centerline.size() >= 2, "PDM-Closed needs a route centerline with at least 2 points, got {}",
          centerline.size());
  require(int(forecast.steps.size()) >= kPdmClosedStates, "PDM-Closed's forecast needs {} steps, got {}",
          kPdmClosedStates, forecast.steps.size());
  require(std::isfinite(input.ego.x) && std::isfinite(input.ego.y) && std::isfinite(input.ego.vx),
          "PDM-Closed: non-finite ego state");
  require(input.speed_limit_mps > 0, "PDM-Closed: speed limit must be positive, got {}", input.speed_limit_mps);
  const double max_target_speed = kSpeedFractions.back() * input.speed_limit_mps;
  // Red lights the ego stands fully inside are PDM-Closed's initial collisions: its leader search
  // skips them (§9); they stay in the forecast, where v2's TLC sees them as NAVSIM's scorer does.
  const Geometry footprint = Geometry::from_box(ego_vehicle::footprint(SE2(input.ego.x, input.ego.y, input.ego.heading)));
  std::set<MapId> collided_lights;  // their lane connectors
  for (const OccupancyMap::RedLight& light : input.red_lights)
    if (light.polygon->contains(footprint)) collided_lights.insert(light.lane_connector_id);
  std::vector<std::vector<EgoState>> proposals;
  for (double offset : kLateralOffsets) {
    const DiscretePath path = offset == 0 ? centerline : centerline.parallel(offset);
    const double start = path.line().project({input.ego.x, input.ego.y}).s;
    const Corridor corridor = driving_corridor(path, start, max_target_speed);
    std::vector<std::vector<CorridorEntry>> entries(kSteps + 1);
    for (int step = kLeaderUpdateEvery; step <= kSteps; step += kLeaderUpdateEvery)
      entries[step] = corridor_entries(path, corridor, forecast.steps[step], collided_lights);
    for (double fraction : kSpeedFractions)
      proposals.push_back(idm_proposal(path, fraction * input.speed_limit_mps, start, input.ego, entries, forecast));
  }
  return proposals;
}

PdmClosedProposals simulated_pdm_closed_proposals(const PdmClosedInput& input, const Observation& forecast,
                                                  const MetricCache& cache) {
  PdmClosedProposals p;
  p.states = pdm_closed_proposals(input, cache.centerline, forecast);
  std::vector<std::vector<EgoState>> references;
  for (const std::vector<EgoState>& states : p.states)
    references.emplace_back(states.begin(), states.begin() + kNumSimulationStates);
  p.simulated = simulate_trajectories(input.ego, references);
  for (const std::vector<EgoState>& states : p.simulated) p.geometry.push_back(pdm_geometry(states, cache));
  return p;
}

std::vector<EgoState> select_pdm_closed_proposal(const PdmClosedProposals& proposals,
                                                 const MetricCache& forecast_cache) {
  const std::vector<double> scores = forecast_cache.version == NavsimVersion::v2
                                         ? epdms_proposal_scores(proposals, forecast_cache)
                                         : pdms_proposal_scores(proposals, forecast_cache);
  // The arg-max, the first proposal on ties.
  return proposals.states[size_t(std::max_element(scores.begin(), scores.end()) - scores.begin())];
}

std::vector<EgoState> pdm_closed_trajectory(const PdmClosedInput& input, const MetricCache& forecast_cache) {
  return select_pdm_closed_proposal(
      simulated_pdm_closed_proposals(input, forecast_cache.observation, forecast_cache), forecast_cache);
}

PdmClosedRun run_pdm_closed(const Scene& scene, const MetricCache& cache) {
  PdmClosedRun run{pdm_closed_input(scene, cache), {}, {}};
  run.forecast = pdm_closed_forecast(run.input);
  run.proposals = simulated_pdm_closed_proposals(run.input, run.forecast, cache);
  return run;
}

void add_pdm_closed_reference(PdmClosedRun& run, MetricCache& cache) {
  std::swap(cache.observation, run.forecast);
  try {
    cache.reference_trajectory = select_pdm_closed_proposal(run.proposals, cache);
  } catch (...) {
    std::swap(cache.observation, run.forecast);
    throw;
  }
  std::swap(cache.observation, run.forecast);
}

void add_pdm_closed_reference(const Scene& scene, MetricCache& cache) {
  PdmClosedRun run = run_pdm_closed(scene, cache);
  add_pdm_closed_reference(run, cache);
}

}  // namespace sgdrive
