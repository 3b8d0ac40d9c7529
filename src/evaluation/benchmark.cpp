#include "evaluation/benchmark.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/parallel.h"
#include "common/progress.h"
#include "evaluation/results.h"
#include "metrics/pdm_closed.h"
#include "metrics/scorer.h"
#include "train/job.h"

namespace sgdrive {
namespace {

// One metric's score of `trajectory` for `scene`, into `row`.
void score_scene(const Scene& scene, const MetricCache& cache, const Trajectory& trajectory, Metric metric,
                 SceneRow& row) {
  if (metric == Metric::epdms) {
    EpdmsResult result = score_proposals_epdms(cache, {trajectory});
    row.reference_available = result.reference_available;
    row.epdms = std::move(result.proposals.at(0));
    row.log_name = scene.metadata.log_name;
    row.timestamp_us = scene.current().timestamp_us;
  } else {
    const PdmResult result = score_proposals(cache, {trajectory});
    row.values = pdms_values(result.proposals.at(0));
    row.reference_available = result.reference_available;
  }
  row.valid = true;
}

nlohmann::json plans_json(const std::vector<PlannedScene>& plans, const std::map<std::string, double>& counters) {
  nlohmann::json payload = {{"counters", counters}, {"plans", nlohmann::json::array()}};
  for (const PlannedScene& p : plans) {
    nlohmann::json poses = nullptr;
    if (p.trajectory) {
      poses = nlohmann::json::array();
      for (const SE2& pose : p.trajectory->poses) poses.push_back({pose.x, pose.y, pose.heading});
    }
    payload["plans"].push_back(
        {{"poses", poses}, {"interval_s", p.trajectory ? p.trajectory->interval_s : 0.0}, {"error", p.error}});
  }
  return payload;
}

}  // namespace

std::vector<Metric> parse_metrics(const std::vector<std::string>& names) {
  require(!names.empty(), "--metric: name at least one of pdms, epdms");
  std::vector<Metric> metrics;
  for (const std::string& name : names) {
    require(name == "pdms" || name == "epdms", "--metric '{}': expected 'pdms' (NAVSIM v1.1) or 'epdms' (NAVSIM v2)",
            name);
    require(std::count(names.begin(), names.end(), name) == 1, "--metric '{}' is named twice", name);
    metrics.push_back(name == "epdms" ? Metric::epdms : Metric::pdms);
  }
  return metrics;
}

const char* metric_name(Metric metric) { return metric == Metric::epdms ? "epdms" : "pdms"; }

std::vector<SceneRow> evaluate_scene(const Dataset& data, const std::string& token, const Agent& agent,
                                     const std::vector<Metric>& metrics, std::optional<Trajectory>& planned,
                                     const PlannedScene* given) {
  std::vector<SceneRow> rows(metrics.size());
  for (SceneRow& row : rows) row.token = token;
  std::optional<Scene> scene;
  std::optional<Trajectory> plan;
  try {
    scene = data.scene(token, given ? SensorRequest::none() : agent.sensors());
    if (given) {
      require(given->trajectory.has_value(), "{}", given->error);
      plan = given->trajectory;
    } else if (!agent.privileged()) {
      plan = plan_scene(agent, *scene);
    }
  } catch (const Error& e) {
    for (SceneRow& row : rows) row.error = e.what();
    return rows;
  }
  std::optional<PdmClosedRun> pdm_closed;  // the same for both metrics: planned once
  for (size_t m = 0; m < rows.size(); ++m) try {
      MetricCache cache = build_metric_cache(*scene, metrics[m] == Metric::epdms ? NavsimVersion::v2 : NavsimVersion::v1);
      if (!pdm_closed) pdm_closed = run_pdm_closed(*scene, cache);
      add_pdm_closed_reference(*pdm_closed, cache);  // the metric cache holds PDM-Closed's trajectory (§8)
      const Trajectory trajectory = plan ? *plan : plan_scene(agent, *scene, cache);
      if (!planned) planned = trajectory;  // a privileged agent's first metric's plan
      score_scene(*scene, cache, trajectory, metrics[m], rows[m]);
    } catch (const Error& e) {
      rows[m].error = e.what();
    }
  return rows;
}

void add_extended_comfort(std::vector<SceneRow>& rows) {
  std::vector<ScoredFrame> frames;
  std::vector<SceneRow*> valid_rows;
  for (SceneRow& r : rows)
    if (r.valid) {
      frames.push_back({r.log_name, r.timestamp_us, &r.epdms.simulated});
      valid_rows.push_back(&r);
    }
  const std::vector<double> ec = extended_comfort_per_frame(frames);
  for (size_t i = 0; i < valid_rows.size(); ++i) {
    set_extended_comfort(valid_rows[i]->epdms, ec[i]);
    valid_rows[i]->values = epdms_values(valid_rows[i]->epdms);
    valid_rows[i]->epdms.simulated.clear();
  }
}

std::optional<std::vector<PlannedScene>> plans_of_every_rank(const Dataset& data, const std::vector<std::string>& tokens,
                                                             const Agent& agent, int threads,
                                                             std::map<std::string, double>& counters) {
  const JobPlace job = job_place();
  const RowRange share = contiguous_share(int64_t(tokens.size()), job.rank, job.size);
  const size_t begin = size_t(share.begin), end = size_t(share.end);
  std::vector<PlannedScene> mine(end - begin);
  spdlog::info("rank {} of {} plans scenes {}..{} of {}", job.rank, job.size, begin + 1, end, tokens.size());
  Progress progress(fmt::format("plan {} (rank {} of {})", agent.name(), job.rank, job.size), mine.size(), "scenes");
  parallel_for(mine.size(), resolve_threads(threads), [&](size_t i) {
    try {
      mine[i].trajectory = plan_scene(agent, data.scene(tokens[begin + i], agent.sensors()));
    } catch (const Error& e) {
      mine[i].error = e.what();
    }
    progress.advance();
  });
  progress.finish();
  const std::vector<std::string> all = gather_on_main("evaluate-plans", plans_json(mine, agent.counters()).dump());
  if (!job.main()) return std::nullopt;
  std::vector<PlannedScene> plans;
  counters.clear();
  for (const std::string& text : all) {
    const nlohmann::json part = nlohmann::json::parse(text);
    for (const auto& [name, value] : part["counters"].items()) counters[name] += value.get<double>();
    for (const nlohmann::json& p : part["plans"]) {
      PlannedScene plan{std::nullopt, p["error"].get<std::string>()};
      if (!p["poses"].is_null()) {
        plan.trajectory = Trajectory{{}, p["interval_s"].get<double>()};
        for (const nlohmann::json& pose : p["poses"]) plan.trajectory->poses.emplace_back(pose[0], pose[1], pose[2]);
      }
      plans.push_back(std::move(plan));
    }
  }
  return plans;
}

std::optional<BenchmarkResult> run_benchmark(const Dataset& data, const std::vector<std::string>& tokens,
                                             const Agent& agent, const std::vector<Metric>& metrics, int threads) {
  // A privileged agent (human, PDM-Closed) plans with the metric cache: rank 0 runs it alone.
  const JobPlace job = job_place();
  BenchmarkResult result;
  std::optional<std::vector<PlannedScene>> given;
  if (job.size > 1 && !agent.privileged()) {
    given = plans_of_every_rank(data, tokens, agent, threads, result.agent_counters);
    if (!given) return std::nullopt;
  }
  if (!job.main()) return std::nullopt;

  result.rows.assign(metrics.size(), std::vector<SceneRow>(tokens.size()));
  result.plans.resize(tokens.size());
  Progress progress("evaluate " + agent.name(), tokens.size(), "scenes");
  parallel_for(tokens.size(), resolve_threads(threads), [&](size_t i) {
    std::vector<SceneRow> scene_rows =
        evaluate_scene(data, tokens[i], agent, metrics, result.plans[i], given ? &(*given)[i] : nullptr);
    for (size_t m = 0; m < scene_rows.size(); ++m) result.rows[m][i] = std::move(scene_rows[m]);
    progress.advance();
  });
  progress.finish();
  if (!given) result.agent_counters = agent.counters();
  for (size_t m = 0; m < metrics.size(); ++m)
    if (metrics[m] == Metric::epdms) add_extended_comfort(result.rows[m]);
  result.seconds = progress.elapsed_seconds();
  return result;
}

}  // namespace sgdrive
