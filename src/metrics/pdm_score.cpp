#include "metrics/pdm_score.h"

#include <cmath>

#include "common/error.h"

namespace sgdrive {
namespace {

// Weights of the weighted average (§5 Aggregate); DDC is computed but weighs 0 in v1.1.
constexpr double kProgressWeight = 5, kTtcWeight = 5, kComfortWeight = 2, kDdcWeight = 0;

void check_unit(double v, const char* name) {
  require(std::isfinite(v) && v >= 0 && v <= 1, "pdm score: {} = {} is outside [0, 1]", name, v);
}

}  // namespace

double pdm_score(const PdmSubScores& s) {
  check_unit(s.no_collision, "NC");
  check_unit(s.drivable_area, "DAC");
  check_unit(s.driving_direction, "DDC");
  check_unit(s.time_to_collision, "TTC");
  check_unit(s.ego_progress, "EP");
  check_unit(s.comfort, "C");
  const double weighted = kProgressWeight * s.ego_progress + kTtcWeight * s.time_to_collision +
                          kComfortWeight * s.comfort + kDdcWeight * s.driving_direction;
  const double total = kProgressWeight + kTtcWeight + kComfortWeight + kDdcWeight;
  return s.no_collision * s.drivable_area * weighted / total;
}

double mean_score(const std::vector<double>& scene_scores) {
  require(!scene_scores.empty(), "pdm score: no scenes to average");
  double sum = 0;
  for (double v : scene_scores) sum += v;
  return sum / double(scene_scores.size());
}

}  // namespace sgdrive
