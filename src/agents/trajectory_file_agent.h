// Trajectories a user supplies from a planner written in any language: a file with 8 poses per
// scene token, each (x, y, heading) of the rear axle in the current ego frame (x forward, y left;
// metres, radians) at 0.5, 1.0, …, 4.0 s, as NAVSIM's `Trajectory` (docs/reference/navsim.md §1). Formats:
//   JSON      {"<token>": [[x, y, heading], … 8 poses], …}
//   CSV long  header token,pose,x,y,heading — one row per pose, pose = 0 … 7
//   CSV wide  header token,x_0,y_0,heading_0,…,x_7,y_7,heading_7 — one row per token
//   .pkl      a NAVSIM submission pickle (navsim/submission.h): its first-stage predictions
// A malformed file (syntax, header, a cell that is not a number, a duplicated token or pose) is an
// Error naming the file and line. A token whose poses are not 8 or not finite is kept with its
// error: planning it throws that error, so its row is NAVSIM's valid = False, as an agent that
// fails is. A token absent from the file fails the same way.
#pragma once

#include <map>
#include <string>

#include "agents/agent.h"

namespace sgdrive {

// One token's entry: its trajectory, or why it cannot be scored.
struct SuppliedTrajectory {
  Trajectory trajectory;
  std::string error;  // empty: valid
};

// Reads a trajectory file (format chosen by the extension, .json or .csv). Error on a malformed file.
std::map<std::string, SuppliedTrajectory> read_trajectory_file(const std::string& path);

class TrajectoryFileAgent : public Agent {
 public:
  explicit TrajectoryFileAgent(const std::string& path);
  std::string name() const override { return "trajectories"; }
  Trajectory plan(const AgentInput& input) const override;
  const std::map<std::string, SuppliedTrajectory>& entries() const { return entries_; }

 private:
  std::string path_;
  std::map<std::string, SuppliedTrajectory> entries_;
};

}  // namespace sgdrive
