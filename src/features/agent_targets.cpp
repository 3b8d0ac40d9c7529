#include "features/agent_targets.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/error.h"

namespace sgdrive {
namespace {

double distance_to_segment(Vec2 p, Vec2 a, Vec2 b) {
  Vec2 ab = b - a;
  double length_sq = std::max(dot(ab, ab), 1e-6);  // the released filter's clamp: a point segment
  double t = std::clamp(dot(p - a, ab) / length_sq, 0.0, 1.0);
  return distance(p, a + ab * t);
}

double distance_to_path(Vec2 p, const std::vector<Vec2>& path) {
  if (path.size() == 1) return distance(p, path[0]);
  double best = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k + 1 < path.size(); ++k) best = std::min(best, distance_to_segment(p, path[k], path[k + 1]));
  return best;
}

}  // namespace

int agent_label(AgentClass cls) {
  switch (cls) {
    case AgentClass::vehicle: return 0;
    case AgentClass::pedestrian: return 1;
    case AgentClass::bicycle: return 2;
    default: return -1;
  }
}

void read_config(ConfigReader& reader, AgentTargetConfig& config) {
  reader.get("fov_deg", config.fov_deg, 0.0, 360.0);
  reader.get("max_abs_xy_m", config.max_abs_xy_m, 0.0, 500.0);
  reader.get("trajectory_filter", config.trajectory_filter);
  reader.get("trajectory_filter_m", config.trajectory_filter_m, 0.0, 500.0);
  reader.finish();
}

std::vector<AgentTarget> safety_critical_agents(const Frame& frame, const std::vector<Vec2>& ego_path,
                                                const AgentTargetConfig& config, int max_agents) {
  require(!config.trajectory_filter || !ego_path.empty(), "frame {}: the trajectory filter needs an ego path",
          frame.token);
  struct Candidate {
    double distance;
    AgentTarget target;
  };
  std::vector<Candidate> kept;
  for (const Annotation& a : frame.annotations) {
    const Box3& b = a.box;
    int label = agent_label(a.cls);
    if (label < 0) continue;
    require(std::isfinite(b.x) && std::isfinite(b.y), "frame {}: agent {} has a non-finite centre ({}, {})",
            frame.token, a.track_token, b.x, b.y);
    double azimuth_deg = std::atan2(b.y, b.x) * 180 / M_PI;
    if (std::abs(azimuth_deg) > config.fov_deg / 2) continue;
    if (std::abs(b.x) > config.max_abs_xy_m || std::abs(b.y) > config.max_abs_xy_m) continue;
    if (config.trajectory_filter && distance_to_path({b.x, b.y}, ego_path) > config.trajectory_filter_m) continue;
    AgentTarget t{label,
                  {static_cast<float>(b.x), static_cast<float>(b.y), static_cast<float>(b.z),
                   static_cast<float>(b.length), static_cast<float>(b.width), static_cast<float>(b.height),
                   static_cast<float>(b.heading)},
                  a.track_token};
    kept.push_back({std::hypot(b.x, b.y), t});
  }
  std::stable_sort(kept.begin(), kept.end(),
                   [](const Candidate& l, const Candidate& r) { return l.distance < r.distance; });
  std::vector<AgentTarget> out;
  for (size_t k = 0; k < kept.size() && static_cast<int>(k) < max_agents; ++k) out.push_back(kept[k].target);
  return out;
}

}  // namespace sgdrive
