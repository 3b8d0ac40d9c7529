// A NAVSIM scene: a window of 4 history + 10 future frames of one log; frame index 3 is the
// current frame and its token is the scene token (docs/reference/navsim.md §2).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "scene/frame.h"
#include "scene/map.h"

namespace sgdrive {

// Poses relative to the current rear-axle pose, one every interval_s (docs/reference/navsim.md §1: 8 at 0.5 s).
struct Trajectory {
  std::vector<SE2> poses;
  double interval_s = 0.5;
};

struct SceneMetadata {
  std::string token;
  std::string log_name;
  std::string map_name;
  std::string split;
  int first_frame = 0;  // index of the window's first frame in its log
};

struct Scene {
  static constexpr int kNumHistoryFrames = 4;
  static constexpr int kNumFutureFrames = 10;
  static constexpr int kNumFrames = kNumHistoryFrames + kNumFutureFrames;
  static constexpr int kCurrentFrame = kNumHistoryFrames - 1;

  SceneMetadata metadata;
  std::vector<Frame> frames;       // kNumFrames, oldest first
  std::shared_ptr<const Map> map;

  const Frame& current() const { return frames.at(kCurrentFrame); }
  // Future rear-axle poses in the current ego frame: frames 4, 5, ... (8 poses = 4 s).
  Trajectory future_trajectory(int num_poses = 8) const;
  // History poses (frames 0..3) in the current ego frame; the last is the identity.
  Trajectory history_trajectory() const;
};

// Scene windows of a log: every `frame_interval` frames from frame 0, full windows only, and
// (with require_route) only windows whose current frame has a route (docs/reference/navsim.md §2).
std::vector<SceneMetadata> scene_windows(const Log& log, const std::string& split, int frame_interval = 1,
                                         bool require_route = true);

}  // namespace sgdrive
