#include "report/markdown.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>

#include "common/error.h"

namespace sgdrive {
namespace {

std::string write_temp(const std::string& name, const std::string& text) {
  std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

TEST(Markdown, FormatNumber) {
  EXPECT_EQ(format_number(87.654, 1), "87.7");
  EXPECT_EQ(format_number(0.5, 3), "0.500");
  EXPECT_EQ(format_number(-2, 0), "-2");
  EXPECT_EQ(format_number(std::numeric_limits<double>::quiet_NaN(), 2), "—");
}

TEST(Markdown, TableAlignsNumbersRightAndEscapesPipes) {
  EXPECT_EQ(markdown_table({"agent", "PDMS"}, {{"a|b", "80.1"}, {"c", "—"}}),
            "| agent | PDMS |\n"
            "|:---|---:|\n"
            "| a\\|b | 80.1 |\n"
            "| c | — |\n");
  EXPECT_THROW(markdown_table({"a", "b"}, {{"1"}}), Error);
}

TEST(Markdown, ScoreTableInNavsimOrderWithMissingCells) {
  std::string a = write_temp("a.json", R"({"metric": "pdms", "agent": "a", "mean": {
      "score": 0.8123, "comfort": 1.0, "ego_progress": 0.75, "no_at_fault_collisions": 0.97,
      "drivable_area_compliance": 0.9, "time_to_collision_within_bound": null}})");
  std::string b = write_temp("b.json", R"({"metric": "pdms", "mean": {
      "score": 0.5, "no_at_fault_collisions": 1, "drivable_area_compliance": 0.5,
      "ego_progress": 0.25, "time_to_collision_within_bound": 0.875}})");
  EXPECT_EQ(score_table({{"SGDrive", a}, {"constant velocity", b}}),
            "| Agent | NC | DAC | EP | TTC | C | PDMS |\n"
            "|:---|---:|---:|---:|---:|---:|---:|\n"
            "| SGDrive | 97.0 | 90.0 | 75.0 | — | 100.0 | 81.2 |\n"
            "| constant velocity | 100.0 | 50.0 | 25.0 | 87.5 | — | 50.0 |\n");
}

TEST(Markdown, ScoreTableSaysHowManyScenesAnAgentFailedOn) {
  std::string all = write_temp("all.json", R"({"metric": "pdms", "scenes": 4, "valid": 4, "mean": {"score": 0.5}})");
  std::string some = write_temp("some.json", R"({"metric": "pdms", "scenes": 4, "valid": 3, "mean": {"score": 0.25}})");
  EXPECT_EQ(score_table({{"human", all}, {"text", some}}),
            "| Agent | PDMS |\n"
            "|:---|---:|\n"
            "| human | 50.0 |\n"
            "| text (3 of 4 scenes scored) | 25.0 |\n");
  std::string bad = write_temp("bad.json", R"({"metric": "pdms", "scenes": 4, "valid": "3", "mean": {"score": 0.25}})");
  try {
    score_table({{"x", bad}});
    FAIL() << "a non-numeric count was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.json: field 'valid'"), std::string::npos) << e.what();
  }
}

TEST(Markdown, EpdmsHeadersAndUnknownColumnsLast) {
  std::string e = write_temp("e.json", R"({"metric": "epdms", "mean": {
      "score": 0.6, "pdm_score": 0.62, "lane_keeping": 0.9, "two_frame_extended_comfort": 0.8, "extra": 0.1}})");
  EXPECT_EQ(score_table({{"x", e}}, 1, 2),
            "| Agent | LK | EC | pdm_score | EPDMS | extra |\n"
            "|:---|---:|---:|---:|---:|---:|\n"
            "| x | 0.90 | 0.80 | 0.62 | 0.60 | 0.10 |\n");
}

TEST(Markdown, ScoreTableErrorsNameTheFile) {
  std::string pdms = write_temp("p.json", R"({"metric": "pdms", "mean": {"score": 0.5}})");
  std::string epdms = write_temp("q.json", R"({"metric": "epdms", "mean": {"score": 0.5}})");
  std::string text = write_temp("t.json", R"({"metric": "pdms", "mean": {"score": "high"}})");
  std::string no_mean = write_temp("n.json", R"({"metric": "pdms"})");
  auto message = [](const std::vector<ScoreEntry>& entries) {
    try {
      score_table(entries);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({{"a", pdms}, {"b", epdms}}).find("q.json"), std::string::npos);
  EXPECT_NE(message({{"a", text}}).find("t.json: field 'mean.score'"), std::string::npos);
  EXPECT_NE(message({{"a", no_mean}}).find("n.json"), std::string::npos);
  EXPECT_NE(message({{"a", ::testing::TempDir() + "/absent.json"}}).find("absent.json"), std::string::npos);
}

TEST(Markdown, FiguresTableUnionOfNames) {
  std::map<std::string, double> model{{"occ_iou", 0.413}, {"goal_l1_m", 1.5}};
  std::map<std::string, double> baseline{
      {"occ_iou", 0}, {"agent_recall", 0}, {"goal_l1_m", std::numeric_limits<double>::quiet_NaN()}};
  EXPECT_EQ(figures_table({{"model", model}, {"baseline", baseline}}, 2),
            "| figure | model | baseline |\n"
            "|:---|---:|---:|\n"
            "| agent_recall | — | 0.00 |\n"
            "| goal_l1_m | 1.50 | — |\n"
            "| occ_iou | 0.41 | 0.00 |\n");
}

}  // namespace
}  // namespace sgdrive
