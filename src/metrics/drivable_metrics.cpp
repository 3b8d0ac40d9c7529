#include "metrics/drivable_metrics.h"

#include <algorithm>

#include "common/error.h"

namespace sgdrive {

double drivable_area_compliance(const PdmGeometry& geometry) {
  bool left_area = std::any_of(geometry.steps.begin(), geometry.steps.end(),
                               [](const PdmStep& step) { return step.non_drivable; });
  return left_area ? 0 : 1;
}

double driving_direction_compliance(const PdmGeometry& geometry, NavsimVersion version) {
  // docs/reference/navsim.md §5 DDC: a window of 11 step lengths (1 s at 0.1 s, the first step's length being 0)
  // counted where ONCOMING; thresholds 2 m and 6 m on the largest window sum.
  constexpr size_t kWindow = 11;
  constexpr double kCompliantM = 2, kViolationM = 6;
  const std::vector<PdmStep>& steps = geometry.steps;
  std::vector<double> oncoming_length(steps.size(), 0);
  const bool mask_intersections = version == NavsimVersion::v2;
  for (size_t t = 1; t < steps.size(); ++t)
    if (steps[t].oncoming && !(mask_intersections && steps[t].center_in_intersection))
      oncoming_length[t] = distance(steps[t].center, steps[t - 1].center);
  double most = 0;
  for (size_t t = 0; t < steps.size(); ++t) {
    size_t first = t + 1 >= kWindow ? t + 1 - kWindow : 0;
    double sum = 0;
    for (size_t i = first; i <= t; ++i) sum += oncoming_length[i];
    most = std::max(most, sum);
  }
  if (most < kCompliantM) return 1;
  return most < kViolationM ? 0.5 : 0;
}

double lane_keeping(const PdmGeometry& geometry, const Polyline& centerline) {
  // §6 LK: lane_keeping_deviation_limit 0.5 m over ceil(2.0 s / 0.1 s) = 20 consecutive steps.
  constexpr double kDeviationLimitM = 0.5;
  constexpr int kStepsRequired = 20;
  require(centerline.size() >= 2, "lane keeping: centerline has {} points, need 2", centerline.size());
  int consecutive = 0;
  for (const PdmStep& step : geometry.steps) {
    if (step.center_in_intersection) continue;
    consecutive = centerline.within(step.center, kDeviationLimitM) ? 0 : consecutive + 1;
    if (consecutive >= kStepsRequired) return 0;
  }
  return 1;
}

}  // namespace sgdrive
