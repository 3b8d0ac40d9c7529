#include "metrics/drivable_metrics.h"

#include <algorithm>

namespace sgdrive {

double drivable_area_compliance(const PdmGeometry& geometry) {
  bool left_area = std::any_of(geometry.steps.begin(), geometry.steps.end(),
                               [](const PdmStep& step) { return step.non_drivable; });
  return left_area ? 0 : 1;
}

double driving_direction_compliance(const PdmGeometry& geometry) {
  // navsim.md §5 DDC: a window of 11 step lengths (1 s at 0.1 s, the first step's length being 0)
  // counted where ONCOMING; thresholds 2 m and 6 m on the largest window sum.
  constexpr size_t kWindow = 11;
  constexpr double kCompliantM = 2, kViolationM = 6;
  const std::vector<PdmStep>& steps = geometry.steps;
  std::vector<double> oncoming_length(steps.size(), 0);
  for (size_t t = 1; t < steps.size(); ++t)
    if (steps[t].oncoming) oncoming_length[t] = distance(steps[t].center, steps[t - 1].center);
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

}  // namespace sgdrive
