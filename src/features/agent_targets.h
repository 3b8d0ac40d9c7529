// Safety-critical agents, the ground truth of SGDrive's agent queries (docs/reference/sgdrive.md §6.2): the
// vehicles, pedestrians and bicycles in front of the ego, within the front camera's 60° and 32 m,
// nearest first, as 7-d boxes in the annotated frame's ego frame.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "common/config.h"
#include "scene/frame.h"
#include "scene/scene.h"

namespace sgdrive {

// Detection classes of the agent head: vehicle 0, pedestrian 1, bicycle 2; 3 is "no object".
constexpr int kAgentNoObject = 3;
// -1 for the classes the head does not detect (cones, barriers, signs, generic objects).
int agent_label(AgentClass cls);

struct AgentTargetConfig {
  double fov_deg = 60;           // azimuth atan2(y, x) of the centre within ±fov/2 (inclusive)
  double max_abs_xy_m = 32;      // |x| and |y| of the centre at most this (inclusive)
  bool trajectory_filter = false;  // the released code's unused 16 m filter (§6.2, §14): off
  double trajectory_filter_m = 16;
};
void read_config(ConfigReader& reader, AgentTargetConfig& config);

struct AgentTarget {
  int label = 0;                 // 0, 1, 2
  std::array<float, 7> box{};    // x, y, z, length, width, height, yaw (no velocity)
  std::string track_token;
};

// The selection of §6.2 over one frame's annotations, sorted by centre distance (stable, so equal
// distances keep annotation order), the nearest `max_agents` kept (the agent query count N_q). With config.trajectory_filter, only boxes whose centre lies
// within trajectory_filter_m of the polyline `ego_path` (in the same frame) are kept; `ego_path`
// is unused otherwise.
std::vector<AgentTarget> safety_critical_agents(const Frame& frame, const std::vector<Vec2>& ego_path,
                                                const AgentTargetConfig& config, int max_agents);

}  // namespace sgdrive
