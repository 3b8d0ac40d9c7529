#include "evaluation/evaluate.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <set>

#include "agents/trajectory_file_agent.h"
#include "common/atomic_file.h"
#include "common/error.h"
#include "evaluation/benchmark.h"
#include "evaluation/results.h"
#include "scene/dataset.h"

namespace sgdrive {
namespace {

// Supplied trajectories for scenes outside the split are not an error (a file may cover several
// splits), but a user who mistyped the split should hear of it.
void report_unused_trajectories(const Agent& agent, const std::vector<std::string>& tokens, const std::string& split) {
  const auto* supplied = dynamic_cast<const TrajectoryFileAgent*>(&agent);
  if (!supplied) return;
  const std::set<std::string> in_split(tokens.begin(), tokens.end());
  size_t unused = 0;
  for (const auto& [token, entry] : supplied->entries()) unused += !in_split.count(token);
  if (unused > 0)
    spdlog::warn("{} of {} supplied trajectories are for scenes outside split '{}'", unused, supplied->entries().size(),
                 split);
}

// Unscored scenes are counted in full and explained for the first few (the CSV marks every one).
constexpr size_t kShownFailures = 3;

// The CSV and the summary (printed and as JSON) of one metric's rows.
void write_results(const EvaluateRequest& request, Metric metric, const std::vector<SceneRow>& rows, double seconds,
                   const std::map<std::string, double>& agent_counters) {
  const std::string name = metric_name(metric);
  size_t failed = 0;
  for (const SceneRow& r : rows)
    if (!r.valid && ++failed <= kShownFailures) spdlog::warn("scene {} not scored ({}): {}", r.token, name, r.error);
  if (failed > kShownFailures) spdlog::warn("{} more scenes not scored ({})", failed - kShownFailures, name);
  nlohmann::json summary = results_summary(rows, metric, agent_counters);
  // An agent that fails everywhere (a text planner that never writes a trajectory) is a result,
  // not a crash: the means stay empty and the warning says why.
  if (summary["valid"] == 0)
    spdlog::warn("{}: no scene of split '{}' could be scored with {} (first error: {})", request.data, request.split,
                 name, rows[0].error);
  summary["data"] = request.data;
  summary["split"] = request.split;
  summary["agent"] = request.agent;
  summary["seconds"] = seconds;

  fmt::print("\n{} on {} '{}' ({}): {} scenes, {} valid ({:.1f} scenes/s)\n", request.agent, request.data,
             request.split, name, rows.size(), summary["valid"].get<int>(), rows.size() / std::max(seconds, 1e-9));
  for (const std::string& column : metric_columns(metric)) {
    const nlohmann::json& mean = summary["mean"][column];
    if (mean.is_null()) fmt::print("  {:<32} -\n", column);
    else fmt::print("  {:<32} {:.4f}\n", column, mean.get<double>());
  }
  if (summary.contains("warnings"))
    for (const nlohmann::json& warning : summary["warnings"]) spdlog::warn("{}", warning.get<std::string>());
  for (const auto& [counter, value] : agent_counters) fmt::print("  {:<32} {}\n", counter, value);
  const std::string out = results_path(request, name);
  write_file_atomic(out, results_csv(rows, metric));
  write_file_atomic(summary_path(out), summary.dump(2) + "\n");
  fmt::print("wrote {} and {}\n", out, summary_path(out));
}

void require_all_scored(const EvaluateRequest& request, Metric metric, const std::vector<SceneRow>& rows) {
  size_t invalid = 0;
  std::vector<std::string> first;
  for (const SceneRow& r : rows)
    if (!r.valid && ++invalid <= kShownFailures) first.push_back(fmt::format("scene {}: {}", r.token, r.error));
  if (invalid == 0) return;
  fail("{}: {} of {} scenes of split '{}' could not be scored with {} ({}{}); --allow-invalid writes the results "
       "with them marked invalid",
       request.data, invalid, rows.size(), request.split, metric_name(metric), fmt::join(first, "; "),
       invalid > first.size() ? "; ..." : "");
}

// Every file the evaluation writes is none of the files it reads.
void require_inputs_kept(const EvaluateRequest& request) {
  std::vector<NamedPath> outputs;
  for (const std::string& metric : request.metrics) {
    const std::string out = results_path(request, metric);
    outputs.push_back({"--out", out});
    outputs.push_back({"--out's summary", summary_path(out)});
  }
  if (!request.submission.empty()) outputs.push_back({"--submission", request.submission});
  require_distinct_outputs(outputs, {{"--data", request.data}, {"--trajectories", request.trajectories}});
}

}  // namespace

std::string results_path(const EvaluateRequest& request, const std::string& metric) {
  return request.metrics.size() == 1 ? request.out : metric_out_path(request.out, metric);
}

void run_evaluate(const EvaluateRequest& request) {
  const std::vector<Metric> metrics = parse_metrics(request.metrics);
  const std::filesystem::path out(request.out);
  require(out.extension() == ".csv", "--out '{}': must end in .csv", request.out);
  require(std::filesystem::is_directory(out.parent_path().empty() ? "." : out.parent_path()),
          "--out '{}': folder '{}' does not exist", request.out, out.parent_path().string());
  require_inputs_kept(request);
  const std::unique_ptr<Agent> agent =
      make_evaluated_agent(request.agent, request.checkpoint, request.agent_options, request.trajectories);
  const Dataset data(request.data);
  const std::vector<std::string> tokens = data.scene_tokens(request.split);
  require(!tokens.empty(), "{}: split '{}' has no scenes", request.data, request.split);
  report_unused_trajectories(*agent, tokens, request.split);

  const std::optional<BenchmarkResult> result = run_benchmark(data, tokens, *agent, metrics, request.threads);
  if (!result) return;  // a rank other than 0 of a distributed job: rank 0 writes
  if (!request.allow_invalid)
    for (size_t m = 0; m < metrics.size(); ++m) require_all_scored(request, metrics[m], result->rows[m]);
  for (size_t m = 0; m < metrics.size(); ++m)
    write_results(request, metrics[m], result->rows[m], result->seconds, result->agent_counters);
  if (request.submission.empty()) return;
  // The layout of the leaderboard the metric belongs to (navsim/submission.h).
  const bool v1 = request.submission_layout.empty() ? metrics == std::vector<Metric>{Metric::pdms}
                                                    : request.submission_layout == "v1.1";
  const Submission submission = plans_submission(tokens, result->plans, request.team,
                                                 v1 ? SubmissionLayout::v1 : SubmissionLayout::v2);
  write_file_atomic(request.submission, submission_pickle(submission));
  fmt::print("wrote {}: {} of {} scenes planned\n", request.submission, submission.first_stage.size(), tokens.size());
}

}  // namespace sgdrive
