#include "metrics/pdm_score.h"

#include <cmath>

#include "common/error.h"

namespace sgdrive {
namespace {

void check_unit(double v, const char* name) {
  require(std::isfinite(v) && v >= 0 && v <= 1, "pdm score: {} = {} is outside [0, 1]", name, v);
}

}  // namespace

double pdm_score(const PdmSubScores& s, const PdmWeights& w) {
  check_unit(s.no_collision, "NC");
  check_unit(s.drivable_area, "DAC");
  check_unit(s.driving_direction, "DDC");
  check_unit(s.time_to_collision, "TTC");
  check_unit(s.ego_progress, "EP");
  check_unit(s.comfort, "C");
  const double weighted = w.ego_progress * s.ego_progress + w.time_to_collision * s.time_to_collision +
                          w.comfort * s.comfort;
  const double total = w.ego_progress + w.time_to_collision + w.comfort;
  return s.no_collision * s.drivable_area * weighted / total;
}

namespace {

// §6 weights: EP 5, TTC 5, LK 2, HC 2, EC 2.
constexpr double kProgressWeight = 5, kTtcWeight = 5, kLaneKeepingWeight = 2, kHistoryComfortWeight = 2, kExtendedComfortWeight = 2;

void check_epdms(const EpdmsSubScores& s) {
  check_unit(s.no_collision, "NC");
  check_unit(s.drivable_area, "DAC");
  check_unit(s.driving_direction, "DDC");
  check_unit(s.traffic_light, "TLC");
  check_unit(s.ego_progress, "EP");
  check_unit(s.time_to_collision, "TTC");
  check_unit(s.lane_keeping, "LK");
  check_unit(s.history_comfort, "HC");
  if (!std::isnan(s.extended_comfort)) check_unit(s.extended_comfort, "EC");
}

double epdms_weighted(const EpdmsSubScores& s, bool with_extended_comfort) {
  check_epdms(s);
  double weighted = kProgressWeight * s.ego_progress + kTtcWeight * s.time_to_collision +
                    kLaneKeepingWeight * s.lane_keeping + kHistoryComfortWeight * s.history_comfort;
  double total = kProgressWeight + kTtcWeight + kLaneKeepingWeight + kHistoryComfortWeight;
  if (with_extended_comfort) {
    weighted += kExtendedComfortWeight * s.extended_comfort;
    total += kExtendedComfortWeight;
  }
  return epdms_multiplier(s) * weighted / total;
}

}  // namespace

double epdms_multiplier(const EpdmsSubScores& s) {
  return s.no_collision * s.drivable_area * s.driving_direction * s.traffic_light;
}

double epdms_pdm_score(const EpdmsSubScores& s) { return epdms_weighted(s, false); }

double epdms_score(const EpdmsSubScores& s) { return epdms_weighted(s, !std::isnan(s.extended_comfort)); }

double mean_score(const std::vector<double>& scene_scores) {
  require(!scene_scores.empty(), "pdm score: no scenes to average");
  double sum = 0;
  for (double v : scene_scores) sum += v;
  return sum / double(scene_scores.size());
}

}  // namespace sgdrive
