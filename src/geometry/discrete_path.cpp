#include "geometry/discrete_path.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"

namespace sgdrive {
namespace {

constexpr double kMinProgress = 1e-5;  // PDMPath.interpolate clips distances to [1e-5, length]

// numpy's unwrap (period 2π): each difference of magnitude ≥ π is replaced by its representative
// in [−π, π) (π when the difference is positive and maps to −π), and the corrections accumulate.
std::vector<double> unwrap(const std::vector<SE2>& states) {
  std::vector<double> out(states.size());
  double correction = 0;
  for (size_t i = 0; i < states.size(); ++i) {
    if (i > 0) {
      const double dd = states[i].heading - states[i - 1].heading;
      double ddmod = std::fmod(dd + M_PI, 2 * M_PI);
      if (ddmod < 0) ddmod += 2 * M_PI;  // np.mod takes the divisor's sign
      ddmod -= M_PI;
      if (ddmod == -M_PI && dd > 0) ddmod = M_PI;
      if (std::abs(dd) >= M_PI) correction += ddmod - dd;
    }
    out[i] = states[i].heading + correction;
  }
  return out;
}

std::vector<Vec2> positions(const std::vector<SE2>& states) {
  std::vector<Vec2> points;
  points.reserve(states.size());
  for (const SE2& s : states) points.push_back(s.position());
  return points;
}

}  // namespace

DiscretePath::DiscretePath(std::vector<SE2> states)
    : states_(std::move(states)), unwrapped_(unwrap(states_)), line_(positions(states_)) {}

SE2 DiscretePath::interpolate(double s) const {
  require(states_.size() >= 2, "a discrete path needs 2 poses to interpolate, has {}", states_.size());
  const std::vector<double>& progress = line_.arc_lengths();
  s = std::clamp(s, kMinProgress, length());
  // scipy's interp1d (linear): the first knot at or after s ends the interval, kept in [1, n−1].
  size_t hi = size_t(std::lower_bound(progress.begin(), progress.end(), s) - progress.begin());
  hi = std::clamp<size_t>(hi, 1, states_.size() - 1);
  const size_t lo = hi - 1;
  const double dx = progress[hi] - progress[lo], t = s - progress[lo];
  auto lerp = [&](double a, double b) {
    const double v = (b - a) / dx * t + a;
    return std::isnan(v) ? 0.0 : v;  // PDMPath zeroes NaN (a zero-length path)
  };
  return {lerp(states_[lo].x, states_[hi].x), lerp(states_[lo].y, states_[hi].y),
          wrap_angle(lerp(unwrapped_[lo], unwrapped_[hi]))};
}

std::vector<Vec2> DiscretePath::substring(double s0, double s1) const {
  s0 = std::clamp(s0, 0.0, length());
  s1 = std::clamp(s1, 0.0, length());
  const std::vector<double>& progress = line_.arc_lengths();
  std::vector<Vec2> inside;
  for (size_t i = 0; i < states_.size(); ++i)
    if (s0 <= progress[i] && progress[i] <= s1) inside.push_back(states_[i].position());
  if (inside.size() > 1) return inside;
  if (s0 == s1) return {line_.point_at(s0)};
  return line_.slice(s0, s1).points();
}

DiscretePath DiscretePath::parallel(double offset) const {
  std::vector<SE2> moved;
  moved.reserve(states_.size());
  for (const SE2& s : states_) {
    const double theta = s.heading + M_PI / 2;
    moved.emplace_back(s.x + std::cos(theta) * offset, s.y + std::sin(theta) * offset, s.heading);
  }
  return DiscretePath(std::move(moved));
}

std::vector<SE2> discrete_states(const Polyline& line) {
  const std::vector<Vec2>& p = line.points();
  std::vector<SE2> states;
  states.reserve(p.size());
  for (size_t i = 0; i < p.size(); ++i) {
    const size_t j = p.size() < 2 ? 0 : std::min(i, p.size() - 2);
    const Vec2 d = p.size() < 2 ? Vec2{} : p[j + 1] - p[j];
    states.emplace_back(p[i], std::atan2(d.y, d.x));
  }
  return states;
}

}  // namespace sgdrive
