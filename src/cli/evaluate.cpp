// sgdrive evaluate: agent × split -> one CSV row per scene with NAVSIM's columns and the summary
// (navsim.md §2, §7): the benchmark number is the mean of the per-scene scores.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "agents/simple_agents.h"
#include "cli/commands.h"
#include "common/atomic_file.h"
#include "common/error.h"
#include "common/parallel.h"
#include "common/progress.h"
#include "metrics/pdm_closed.h"
#include "metrics/scorer.h"
#include "scene/dataset.h"

namespace sgdrive::cli {
namespace {

struct EvaluateRequest {
  std::string data;
  std::string split = "test";
  std::string agent;
  std::string metric = "pdms";
  std::string out;
  int threads = 0;
};

// NAVSIM v1.1's score columns, in its order (§7), after token and valid.
const std::vector<std::string> kScoreColumns = {
    "no_at_fault_collisions",         "drivable_area_compliance", "driving_direction_compliance",
    "ego_progress",                   "time_to_collision_within_bound",
    "comfort",                        "score"};

struct SceneRow {
  std::string token;
  bool valid = false;
  std::vector<double> values;        // kScoreColumns, empty when not valid
  bool reference_available = false;  // EP normalised against PDM-Closed (else its ≤ 5 m branch)
  std::string error;                 // why the scene is not valid
};

std::vector<double> score_values(const ProposalScore& p) {
  const PdmSubScores& s = p.sub;
  return {s.no_collision,  s.drivable_area,       s.driving_direction, s.ego_progress,
          s.time_to_collision, s.comfort, p.score};
}

// One scene, NAVSIM's loop (§2): metric cache -> agent -> score. A failing agent or scene makes
// the row invalid (NAVSIM's valid = False) instead of stopping the whole evaluation.
SceneRow evaluate_scene(const Dataset& data, const std::string& token, const Agent& agent) {
  SceneRow row;
  row.token = token;
  try {
    const Scene scene = data.scene(token, agent.sensors());
    MetricCache cache = build_metric_cache(scene, NavsimVersion::v1);
    add_pdm_closed_reference(scene, cache);  // the metric cache holds PDM-Closed's trajectory (§8)
    const PdmResult result = score_proposals(cache, {plan_scene(agent, scene)});
    row.values = score_values(result.proposals.at(0));
    row.reference_available = result.reference_available;
    row.valid = true;
  } catch (const Error& e) {
    row.error = e.what();
  }
  return row;
}

std::string csv(const std::vector<SceneRow>& rows) {
  std::string out = "token,valid";
  for (const auto& c : kScoreColumns) out += "," + c;
  out += ",pdm_reference\n";
  for (const SceneRow& r : rows) {
    out += fmt::format("{},{}", r.token, r.valid ? "True" : "False");
    for (size_t c = 0; c < kScoreColumns.size(); ++c) out += r.valid ? fmt::format(",{}", r.values[c]) : ",";
    out += r.valid ? fmt::format(",{}\n", r.reference_available ? 1 : 0) : ",\n";
  }
  return out;
}

// "results.csv" -> "results.json", beside it.
std::string summary_path(const std::string& csv_path) {
  return std::filesystem::path(csv_path).replace_extension(".json").string();
}

void run_evaluate(const EvaluateRequest& request) {
  require(request.metric == "pdms", "--metric '{}': only 'pdms' (NAVSIM v1.1) is implemented", request.metric);
  require(std::filesystem::path(request.out).extension() == ".csv", "--out '{}': must end in .csv", request.out);
  const std::unique_ptr<Agent> agent = make_simple_agent(request.agent);
  const Dataset data(request.data);
  const std::vector<std::string> tokens = data.scene_tokens(request.split);
  require(!tokens.empty(), "{}: split '{}' has no scenes", request.data, request.split);

  std::vector<SceneRow> rows(tokens.size());
  Progress progress("evaluate " + request.agent, tokens.size(), "scenes");
  parallel_for(tokens.size(), resolve_threads(request.threads), [&](size_t i) {
    rows[i] = evaluate_scene(data, tokens[i], *agent);
    progress.advance();
  });
  progress.finish();
  const double seconds = progress.elapsed_seconds();

  std::vector<double> sums(kScoreColumns.size(), 0);
  int valid = 0, without_reference = 0;
  for (const SceneRow& r : rows) {
    if (!r.valid) {
      spdlog::warn("scene {} not scored: {}", r.token, r.error);
      continue;
    }
    ++valid;
    without_reference += !r.reference_available;
    for (size_t c = 0; c < sums.size(); ++c) sums[c] += r.values[c];
  }
  require(valid > 0, "{}: no scene of split '{}' could be scored (first error: {})", request.data,
          request.split, rows[0].error);

  nlohmann::json summary = {{"data", request.data},   {"split", request.split}, {"agent", request.agent},
                            {"metric", request.metric}, {"scenes", rows.size()},  {"valid", valid},
                            {"seconds", seconds}};
  fmt::print("\n{} on {} '{}': {} scenes, {} valid ({:.1f} scenes/s)\n", request.agent, request.data,
             request.split, rows.size(), valid, rows.size() / std::max(seconds, 1e-9));
  for (size_t c = 0; c < sums.size(); ++c) {
    const double mean = sums[c] / valid;  // invalid rows are skipped, as NAVSIM's mean(skipna)
    summary["mean"][kScoreColumns[c]] = mean;
    fmt::print("  {:<32} {:.4f}\n", kScoreColumns[c], mean);
  }
  if (without_reference > 0) {
    const std::string warning = fmt::format(
        "{} of {} scenes have no PDM-Closed reference: their EP uses the 'best progress <= 5 m' branch "
        "(EP = 1 unless NC*DAC = 0), so EP and score are not comparable with NAVSIM's", without_reference, valid);
    spdlog::warn("{}", warning);
    summary["warnings"].push_back(warning);
  }
  summary["scenes_without_reference"] = without_reference;
  write_file_atomic(request.out, csv(rows));
  write_file_atomic(summary_path(request.out), summary.dump(2) + "\n");
  fmt::print("wrote {} and {}\n", request.out, summary_path(request.out));
}

}  // namespace

void add_evaluate(CLI::App& app) {
  auto request = std::make_shared<EvaluateRequest>();
  CLI::App* cmd = app.add_subcommand("evaluate", "Score an agent on a split: per-scene CSV with NAVSIM's "
                                                 "columns and a summary JSON beside it");
  cmd->add_option("--data", request->data, "Data set file")->required();
  cmd->add_option("--split", request->split, "Split to evaluate")->capture_default_str();
  cmd->add_option("--agent", request->agent, "human | constant_velocity")->required();
  cmd->add_option("--metric", request->metric, "pdms (NAVSIM v1.1)")->capture_default_str();
  cmd->add_option("--out", request->out, "Per-scene CSV (the summary goes to the .json beside it)")->required();
  cmd->add_option("--threads", request->threads, "Worker threads (0 = all cores)")
      ->check(CLI::Range(0, 1024))
      ->capture_default_str();
  cmd->callback([request] { run_evaluate(*request); });
}

}  // namespace sgdrive::cli
