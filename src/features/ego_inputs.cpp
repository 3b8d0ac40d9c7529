#include "features/ego_inputs.h"

#include "common/error.h"

namespace sgdrive {
namespace {

double normalize(double v, double offset, double span) { return 2 * (v + offset) / span - 1; }
double denormalize(double v, double offset, double span) { return (v + 1) * span / 2 - offset; }

}  // namespace

std::array<float, kWorldEgoDim> world_ego_vector(const Scene& scene) {
  const Frame& now = scene.current();
  SE2 pose = scene.history_trajectory().poses.back();  // the current pose in its own frame
  std::array<float, 4> command = one_hot(now.command);
  return {command[0], command[1], command[2], command[3],
          static_cast<float>(now.ego.acceleration.x), static_cast<float>(now.ego.acceleration.y),
          static_cast<float>(pose.x), static_cast<float>(pose.y), static_cast<float>(pose.heading),
          static_cast<float>(now.ego.velocity.x), static_cast<float>(now.ego.velocity.y)};
}

std::array<float, kPlannerStatusDim> planner_status_vector(const Scene& scene) {
  const Frame& now = scene.current();
  std::array<float, 4> command = one_hot(now.command);
  return {command[0], command[1], command[2], command[3],
          static_cast<float>(now.ego.velocity.x), static_cast<float>(now.ego.velocity.y),
          static_cast<float>(now.ego.acceleration.x), static_cast<float>(now.ego.acceleration.y)};
}

std::array<float, kHistoryDim> history_vector(const Scene& scene) {
  std::vector<SE2> poses = scene.history_trajectory().poses;
  std::array<float, kHistoryDim> out{};
  for (int k = 0; k < Scene::kNumHistoryFrames; ++k) {
    out[3 * k] = static_cast<float>(poses[k].x);
    out[3 * k + 1] = static_cast<float>(poses[k].y);
    out[3 * k + 2] = static_cast<float>(poses[k].heading);
  }
  return out;
}

std::vector<float> normalize_trajectory(const Trajectory& trajectory, const TrajectoryNormalization& n) {
  std::vector<float> out;
  out.reserve(3 * trajectory.poses.size());
  for (const SE2& p : trajectory.poses) {
    out.push_back(static_cast<float>(normalize(p.x, n.x_offset, n.x_span)));
    out.push_back(static_cast<float>(normalize(p.y, n.y_offset, n.y_span)));
    out.push_back(static_cast<float>(normalize(p.heading, n.heading_offset, n.heading_span)));
  }
  return out;
}

Trajectory denormalize_trajectory(const std::vector<float>& values, double interval_s,
                                  const TrajectoryNormalization& n) {
  require(values.size() % 3 == 0, "denormalize_trajectory: {} values is not a whole number of (x, y, heading) poses",
          values.size());
  Trajectory t;
  t.interval_s = interval_s;
  for (size_t k = 0; k < values.size(); k += 3)
    t.poses.emplace_back(denormalize(values[k], n.x_offset, n.x_span), denormalize(values[k + 1], n.y_offset, n.y_span),
                         denormalize(values[k + 2], n.heading_offset, n.heading_span));
  return t;
}

}  // namespace sgdrive
