// NAVSIM's scene filters (navsim/common/dataclasses.py SceneFilter; the yamls under the devkit's
// config/common/train_test_split/scene_filter/), and the windowing they drive (docs/reference/navsim.md §2):
// windows of num_history_frames + num_future_frames frames start every frame_interval frames
// from frame 0 of each log (null: non-overlapping), short windows are dropped, with has_route
// windows whose current frame has no roadblock ids are dropped, then the token list filters, and
// loading stops at max_scenes.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace sgdrive {

struct NavsimSceneFilter {
  int num_history_frames = 4;
  int num_future_frames = 10;
  std::optional<int> frame_interval;  // nullopt: non-overlapping windows
  bool has_route = true;
  std::optional<int> max_scenes;
  std::optional<std::vector<std::string>> log_names;  // nullopt: every log
  std::optional<std::vector<std::string>> tokens;     // nullopt: every window

  int num_frames() const { return num_history_frames + num_future_frames; }
  int interval() const { return frame_interval.value_or(num_frames()); }
};

// The YAML these files are written in: top-level `key: value` pairs, block (`- item`) and flow
// (`[a, b]`) lists, plain and quoted scalars, null/true/false, comments. An unknown key, a value
// of the wrong type or a filter sgdrive cannot honour (synthetic scenes) is an Error naming the
// file, the line and the key.
NavsimSceneFilter parse_scene_filter(const std::string& text, const std::string& file);
NavsimSceneFilter read_scene_filter(const std::string& path);

// A devkit train_test_split yaml (`defaults: [scene_filter: NAME]`, `data_split: SPLIT`): the
// scene filter's name and the OpenScene split (log folder) it draws from.
struct NavsimSplit {
  std::string scene_filter;
  std::string data_split;
};
NavsimSplit read_train_test_split(const std::string& path);

}  // namespace sgdrive
