// The expert's logs scored as NAVSIM scores its human (docs/reference/simworld.md §3,
// docs/reference/navsim.md §3-§5): a small data set of a few logs, every scene's logged future
// simulated with the LQR tracker and bicycle.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "metrics/drivable_metrics.h"
#include "metrics/metric_cache.h"
#include "metrics/pdm_geometry.h"
#include "metrics/resample.h"
#include "metrics/scorer.h"
#include "scene/dataset.h"
#include "simworld/generate.h"

namespace sgdrive {
namespace {

struct HumanRecord {
  int scenes = 0, log_off_road = 0, collisions = 0, off_road = 0, too_close = 0;
};

const HumanRecord& record() {
  static const HumanRecord r = [] {
    WorldPreset preset = parse_world_preset(nlohmann::json::parse(R"({
      "name": "human-score", "seed": 7,
      "splits": {"test": {"towns": 2, "logs_per_town": 2}},
      "town": {"grid_columns": 3, "grid_rows": 3},
      "simulation": {"duration_s": 40},
      "sensors": {"cameras": [{"name": "cam_f0", "width": 32, "height": 18}], "lidar": {"azimuth_steps": 8}}
    })"), "human-score.json");
    const std::string path = (std::filesystem::temp_directory_path() / "sgdrive_human_score_test.db").string();
    generate_dataset(preset, path, 2);
    HumanRecord r;
    Dataset data(path);
    for (const SceneMetadata& m : data.scenes("test")) {
      const Scene scene = data.scene(m.token);
      const MetricCache cache = build_metric_cache(scene, NavsimVersion::v1);
      ++r.scenes;
      // The log itself, before the tracker: the 41 resampled poses.
      const EgoState current = logged_ego_state(cache.ego, cache.timestamp_us);
      const auto logged = resample_trajectory(current, cache.timestamp_us, cache.human_trajectory);
      r.log_off_road += drivable_area_compliance(pdm_geometry(logged, cache)) < 1;
      const PdmSubScores s = score_proposals(cache, {scene.future_trajectory()}).proposals.at(0).sub;
      r.collisions += s.no_collision < 1;
      r.off_road += s.drivable_area < 1;
      r.too_close += s.time_to_collision < 1;
    }
    std::filesystem::remove(path);
    std::printf("human: %d scenes, logged off-road %d, simulated: at-fault collisions %d, off-road %d, TTC %d\n",
                r.scenes, r.log_off_road, r.collisions, r.off_road, r.too_close);
    return r;
  }();
  return r;
}

TEST(HumanScore, EnoughScenesToMean) { EXPECT_GE(record().scenes, 60); }

// Every logged future keeps all four corners in the drivable area (docs/reference/navsim.md §4) at every step.
TEST(HumanScore, LoggedFutureStaysInTheDrivableArea) { EXPECT_EQ(record().log_off_road, 0); }

// Simulated, NAVSIM's tracker starts every scene with straight wheels and runs wide in turns
// (docs/reference/navsim.md §3.4), so a few turning scenes leave the drivable area; collisions stay rarer.
TEST(HumanScore, SimulatedFutureIsMostlyCompliant) {
  const HumanRecord& r = record();
  EXPECT_LE(r.collisions, r.scenes * 0.02);
  EXPECT_LE(r.off_road, r.scenes * 0.08);
}

// The expert keeps NAVSIM's straight-ahead TTC projection (docs/reference/navsim.md §5) clear of the cars
// beside and across its turns, so the human fails TTC about as rarely as NAVSIM's (~0.98).
TEST(HumanScore, SimulatedFutureRarelyClosesIn) { EXPECT_LE(record().too_close, record().scenes * 0.05); }

}  // namespace
}  // namespace sgdrive
