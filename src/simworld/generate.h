// `sgdrive generate`: towns -> simulated logs -> recorded frames with sensors, QA and the scene
// index -> one dataset file. Parallel across logs; every log's randomness comes from its own seed,
// and logs are written in a fixed order, so the file's content does not depend on the thread count.
#pragma once

#include <map>
#include <string>

#include "scene/frame.h"
#include "scene/scene.h"
#include "simworld/preset.h"
#include "simworld/snapshot.h"

namespace sgdrive {

struct SplitSummary {
  int towns = 0, logs = 0;
  int64_t frames = 0, scenes = 0;
  std::map<std::string, int64_t> filtered;  // reason -> count
};

struct GenerateSummary {
  std::map<std::string, SplitSummary> splits;
  double seconds = 0;
  int64_t bytes = 0;
  int64_t total_scenes() const;
  int64_t total_filtered() const;
};

GenerateSummary generate_dataset(const WorldPreset& preset, const std::string& out_path, int threads);
// "wrote OUT (85.8 MB) in 5.0 s: 799 scenes kept, 57 filtered, 169.9 scenes/s".
std::string generation_line(const GenerateSummary& summary, const std::string& out_path);

// A recorded frame from a snapshot: agents within `annotation_range_m` expressed in the ego frame
// in NAVSIM's box layout (docs/reference/navsim.md §11.1). Sensors and QA are added by the caller.
Frame record_frame(const WorldSnapshot& snapshot, const std::string& token, double annotation_range_m);

// 16 lower-case hex characters, like OpenScene's tokens.
std::string make_token(uint64_t seed);

// One scene without sensors, for tests and benchmarks: the first 14 frames (4 history + 10 future)
// of a log simulated from `log_seed` in a default town generated from `town_seed`.
Scene simulated_scene(uint64_t town_seed, const std::string& town_name, uint64_t log_seed);

}  // namespace sgdrive
