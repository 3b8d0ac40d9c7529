// The benchmark loop and its outputs: the CSV and summary of hand-made rows, and a whole split of a
// small generated world scored with both metrics, against the scorer called directly.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "agents/simple_agents.h"
#include "agents/trajectory_file_agent.h"
#include "common/error.h"
#include "evaluation/benchmark.h"
#include "evaluation/results.h"
#include "metrics/pdm_closed.h"
#include "metrics/scorer.h"
#include "simworld/generate.h"
#include "simworld/preset.h"

namespace sgdrive {
namespace {

namespace fs = std::filesystem;

SceneRow row(const std::string& token, std::vector<double> values, bool reference = true) {
  SceneRow r;
  r.token = token;
  r.valid = true;
  r.values = std::move(values);
  r.reference_available = reference;
  return r;
}

TEST(Results, CsvWritesNavsimsColumnsWithEmptyCellsForNanAndInvalidRows) {
  const double nan = std::nan("");
  SceneRow failed;
  failed.token = "cccccccccccccccc";
  failed.error = "no plan";
  const std::vector<SceneRow> rows = {row("aaaaaaaaaaaaaaaa", {1, 1, 1, 0.5, 1, 1, 0.75}),
                                      row("bbbbbbbbbbbbbbbb", {1, 0, 1, nan, 1, 1, 0}, false), failed};
  EXPECT_EQ(results_csv(rows, Metric::pdms),
            "token,valid,no_at_fault_collisions,drivable_area_compliance,driving_direction_compliance,ego_progress,"
            "time_to_collision_within_bound,comfort,score,pdm_reference\n"
            "aaaaaaaaaaaaaaaa,True,1,1,1,0.5,1,1,0.75,1\n"
            "bbbbbbbbbbbbbbbb,True,1,0,1,,1,1,0,0\n"
            "cccccccccccccccc,False,,,,,,,,\n");
}

TEST(Results, SummaryMeansSkipInvalidRowsAndNanCells) {
  const double nan = std::nan("");
  SceneRow failed;
  failed.token = "c";
  const std::vector<SceneRow> rows = {row("a", {1, 1, 1, 0.5, 1, 1, 0.75}), row("b", {1, 0, 1, nan, 1, 0, 0}, false),
                                      failed};
  const nlohmann::json s = results_summary(rows, Metric::pdms, {{"frames_encoded", 3}});
  EXPECT_EQ(s["scenes"], 3);
  EXPECT_EQ(s["valid"], 2);
  EXPECT_DOUBLE_EQ(s["mean"]["drivable_area_compliance"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(s["mean"]["ego_progress"].get<double>(), 0.5);  // the NaN skipped: one value
  EXPECT_DOUBLE_EQ(s["mean"]["comfort"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(s["mean"]["score"].get<double>(), 0.375);
  EXPECT_EQ(s["scenes_without_reference"], 1);
  EXPECT_EQ(s["warnings"].size(), 1u);
  EXPECT_EQ(s["agent_counters"]["frames_encoded"], 3);
  // No valid row: the means are null, not 0.
  EXPECT_TRUE(results_summary({failed}, Metric::epdms, {})["mean"]["score"].is_null());
}

TEST(Results, PathsMetricsAndSubmissions) {
  EXPECT_EQ(metric_out_path("out/r.csv", "epdms"), "out/r-epdms.csv");
  EXPECT_EQ(summary_path("out/r-pdms.csv"), "out/r-pdms.json");
  EXPECT_EQ(parse_metrics({"epdms", "pdms"}), (std::vector<Metric>{Metric::epdms, Metric::pdms}));
  EXPECT_THROW(parse_metrics({"pdms", "pdms"}), Error);
  EXPECT_THROW(parse_metrics({"pmds"}), Error);
  EXPECT_THROW(parse_metrics({}), Error);
  EXPECT_EQ(metric_columns(Metric::epdms).size(), 11u);
  const Submission s = plans_submission({"a", "b"}, {Trajectory{{SE2(1, 0, 0)}, 0.5}, std::nullopt}, {},
                                        SubmissionLayout::v1);
  EXPECT_EQ(s.first_stage.size(), 1u);  // the scene without a plan is left out
  EXPECT_EQ(s.layout, SubmissionLayout::v1);
}

class Benchmark : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    path_ = (fs::temp_directory_path() / ("sgdrive-benchmark-" + std::to_string(::getpid()) + ".sqlite")).string();
    const WorldPreset preset = parse_world_preset(nlohmann::json::parse(R"({
      "name": "benchmark", "seed": 23,
      "splits": {"train": {"towns": 1, "logs_per_town": 1}, "test": {"towns": 1, "logs_per_town": 1}},
      "simulation": {"duration_s": 12},
      "sensors": {"cameras": [{"name": "cam_f0", "width": 32, "height": 18}]}
    })"),
                                                  "benchmark.json");
    generate_dataset(preset, path_, 2);
  }
  static void TearDownTestSuite() { fs::remove(path_); }
  static std::string path_;
};
std::string Benchmark::path_;

// Both metrics of every test scene, as the scorer gives them for the agent's plan on each scene's
// own metric cache; EC is filled in afterwards for the EPDMS rows.
TEST_F(Benchmark, EveryScenesRowsAreTheScorersOnItsOwnCache) {
  const Dataset data(path_);
  const std::vector<std::string> tokens = data.scene_tokens("test");
  ASSERT_GE(tokens.size(), 2u);
  const std::unique_ptr<Agent> agent = make_simple_agent("constant_velocity");
  const std::optional<BenchmarkResult> result = run_benchmark(data, tokens, *agent, {Metric::pdms, Metric::epdms}, 2);
  ASSERT_TRUE(result.has_value());
  ASSERT_EQ(result->rows.size(), 2u);
  int paired = 0;  // frames with an EC
  for (size_t i = 0; i < tokens.size(); ++i) {
    const SceneRow& pdms = result->rows[0][i];
    ASSERT_TRUE(pdms.valid) << pdms.error;
    const Scene scene = data.scene(tokens[i]);
    MetricCache cache = build_metric_cache(scene, NavsimVersion::v1);
    add_pdm_closed_reference(scene, cache);
    const Trajectory plan = plan_scene(*agent, scene);
    ASSERT_TRUE(result->plans[i].has_value());
    EXPECT_EQ(result->plans[i]->poses.size(), plan.poses.size());
    EXPECT_EQ(pdms.values, pdms_values(score_proposals(cache, {plan}).proposals.at(0))) << tokens[i];
    const SceneRow& epdms = result->rows[1][i];
    ASSERT_TRUE(epdms.valid) << epdms.error;
    ASSERT_EQ(epdms.values.size(), 11u);
    // two_frame_extended_comfort, filled once every frame was scored: NaN (an empty cell) for a
    // frame without the log's frame before it, as NAVSIM leaves it.
    const double ec = epdms.values[8];
    EXPECT_TRUE(std::isnan(ec) || (ec >= 0 && ec <= 1)) << ec;
    paired += !std::isnan(ec);
  }
  EXPECT_GE(paired, 1);
}

// A scene the agent cannot plan is an invalid row with the reason; the others are scored.
TEST_F(Benchmark, AFailingSceneIsAnInvalidRowWithItsReason) {
  const Dataset data(path_);
  const std::vector<std::string> tokens = data.scene_tokens("test");
  const fs::path file = fs::temp_directory_path() / ("sgdrive-benchmark-" + std::to_string(::getpid()) + ".json");
  std::ofstream(file) << "{\"" << tokens[0] << "\": [[1,0,0],[2,0,0],[3,0,0],[4,0,0],[5,0,0],[6,0,0],[7,0,0],[8,0,0]]}";
  const TrajectoryFileAgent agent(file.string());
  const std::optional<BenchmarkResult> result = run_benchmark(data, tokens, agent, {Metric::pdms}, 1);
  fs::remove(file);
  ASSERT_TRUE(result.has_value());
  EXPECT_TRUE(result->rows[0][0].valid);
  EXPECT_FALSE(result->rows[0][1].valid);
  EXPECT_FALSE(result->rows[0][1].error.empty());
  EXPECT_FALSE(result->plans[1].has_value());
}

}  // namespace
}  // namespace sgdrive
