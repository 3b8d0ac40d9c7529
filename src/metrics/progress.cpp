#include "metrics/progress.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"
#include "scene/ego_vehicle.h"

namespace sgdrive {
namespace {

double arc_position(const EgoState& s, const Polyline& centerline) {
  require(std::isfinite(s.x) && std::isfinite(s.y) && std::isfinite(s.heading),
          "ego progress: non-finite pose");
  const double d = ego_vehicle::kRearAxleToCenter;
  return centerline.project({s.x + d * std::cos(s.heading), s.y + d * std::sin(s.heading)}).s;
}

}  // namespace

double raw_progress(const std::vector<EgoState>& states, const Polyline& centerline) {
  require(!states.empty(), "ego progress: no states");
  require(centerline.size() >= 2, "ego progress: centerline has {} points, need 2",
          centerline.size());
  return std::max(0.0, arc_position(states.back(), centerline) -
                           arc_position(states.front(), centerline));
}

double masked_progress(double raw, double no_collision, double drivable_area) {
  return raw * no_collision * drivable_area;
}

double ego_progress_score(double agent_masked, double reference_masked, double agent_multiplier) {
  require(std::isfinite(agent_masked) && std::isfinite(reference_masked) && agent_masked >= 0 &&
              reference_masked >= 0,
          "ego progress: progress must be finite and non-negative ({}, {})", agent_masked,
          reference_masked);
  const double best = std::max(agent_masked, reference_masked);
  if (best > kMinProgressForRatio) return agent_masked / best;
  return agent_multiplier != 0 ? 1.0 : 0.0;
}

double ego_progress_score_v2(double agent_raw, double best_masked) {
  require(std::isfinite(agent_raw) && std::isfinite(best_masked) && agent_raw >= 0 && best_masked >= 0,
          "ego progress: progress must be finite and non-negative ({}, {})", agent_raw, best_masked);
  if (best_masked > kMinProgressForRatio) return std::clamp(agent_raw / best_masked, 0.0, 1.0);
  return 1;
}

}  // namespace sgdrive
