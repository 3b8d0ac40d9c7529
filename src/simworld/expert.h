// The ego expert (docs/reference/simworld.md §3), whose logs are the ground truth: it drives a long random route
// with lane following on the baselines, IDM behind whatever is in its swept corridor, stops for
// red and (when it comfortably can) yellow lights, yields at junctions, nudges or changes lane
// around static objects and otherwise stops. A kinematic bicycle on the rear axle (wheel base
// 3.089 m) moves it, so poses, velocities and accelerations are consistent; steering and
// acceleration are rate-limited to stay inside NAVSIM's comfort bounds (docs/reference/navsim.md §5 C).
#pragma once

#include <set>
#include <utility>
#include <vector>

#include "common/config.h"
#include "common/rng.h"
#include "scene/frame.h"
#include "simworld/traffic_driving.h"

namespace sgdrive {

// Ranges the per-log driving style is drawn from: a confident driver that keeps to the limit,
// like nuPlan's humans (NAVSIM's human makes ~0.87 of the progress of PDM-Closed, whose IDM
// drives at the limit with a = 1.5 m/s², docs/reference/navsim.md §9).
struct ExpertConfig {
  double speed_factor_min = 0.92, speed_factor_max = 1.0;     // desired speed / limit
  double time_headway_min = 1.3, time_headway_max = 2.0;      // s
  double min_gap_min = 2.5, min_gap_max = 4.0;                // m, standing distance to a leader
  double max_accel_min = 1.2, max_accel_max = 1.8;            // m/s^2
  double comfort_decel_min = 1.6, comfort_decel_max = 2.4;    // m/s^2
  // m/s^2 in curves: turns slow enough that NAVSIM's tracker, starting every scene with straight
  // wheels (docs/reference/navsim.md §3.4), keeps the logged turn inside the drivable area.
  double lateral_accel_min = 1.0, lateral_accel_max = 1.5;
  double straight_weight = 2.0;  // route choice at junctions: straight vs each turn
};

void read_config(ConfigReader& reader, ExpertConfig& config);

class Expert {
 public:
  Expert(const ExpertConfig& config, Rng rng);

  // Puts the ego on `lane` at rear-axle arc length s, standing, with a route ahead.
  void start(Driver& ego, const LaneGraph& graph, MapId lane, double s);
  // Acceleration and lateral plan for this step; `drivers` (the ego included) are the bodies'
  // owners, whose paths predict where they go.
  void decide(Driver& ego, const DriverView& view, const JunctionManager& junctions, const TrafficScene& scene,
              const std::vector<Driver>& drivers);
  // Steers and moves the bicycle by one step; keeps >= 30 route blocks ahead.
  void advance(Driver& ego);

  // Route as roadblock / roadblock-connector ids: one behind, the current one and the blocks
  // ahead up to (not including) the first one that closes a loop.
  std::vector<MapId> route(const Driver& ego) const;
  EgoStatus status(const Driver& ego) const;

 private:
  void extend_route(Driver& ego);
  bool try_lane_change(Driver& ego, const TrafficScene& scene);

  ExpertConfig config_;
  Rng rng_;
  DriverStyle style_;
  double curvature_ = 0;  // of the rear-axle path: tan(steering) / wheel base
  MapId previous_block_ = kNoId;
  // Roadblock-connector pairs of one junction whose polygons overlap by more than 1 m².
  std::set<std::pair<MapId, MapId>> overlapping_connectors_;
  MapId current_block_ = kNoId;
};

}  // namespace sgdrive
