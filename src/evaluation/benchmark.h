// NAVSIM's benchmark loop (docs/reference/navsim.md §2, §6, §7) over a split: per scene the
// metric cache, the agent's plan and its score, once per metric (PDMS v1.1, EPDMS v2), the scenes
// in parallel; then EPDMS's two-frame extended comfort, which couples consecutive frames of a log.
// The benchmark number is the mean of the per-scene scores (results.h).
//
// In a distributed job (train/job.h) the ranks share out the planning of an agent that plans from
// its inputs, and rank 0 scores every scene as one process does.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "agents/agent.h"
#include "metrics/epdms_scorer.h"
#include "scene/dataset.h"

namespace sgdrive {

enum class Metric { pdms, epdms };

// "pdms" or "epdms", each once; anything else is an Error naming it.
std::vector<Metric> parse_metrics(const std::vector<std::string>& names);
const char* metric_name(Metric metric);

// One scene's result under one metric: a row of the CSV.
struct SceneRow {
  std::string token;
  bool valid = false;
  std::vector<double> values;        // the metric's columns (results.h), empty when not valid; NaN = empty cell
  bool reference_available = false;  // EP normalised against PDM-Closed (else its ≤ 5 m branch)
  std::string error;                 // why the scene is not valid
  // EPDMS: what EC needs once every frame is scored.
  std::string log_name;
  int64_t timestamp_us = 0;
  EpdmsProposal epdms;
};

// What a rank planned for a scene, or why it could not.
struct PlannedScene {
  std::optional<Trajectory> trajectory;
  std::string error;
};

// One scene, NAVSIM's loop: metric cache -> agent -> score, once per metric. The agent plans once
// when it is not privileged; a privileged one reads each metric's cache. A failing agent or scene
// makes the rows invalid (NAVSIM's valid = False) instead of stopping the evaluation. `given`: the
// plan a rank made (plans_of_every_rank). `planned` receives the plan that was scored.
std::vector<SceneRow> evaluate_scene(const Dataset& data, const std::string& token, const Agent& agent,
                                     const std::vector<Metric>& metrics, std::optional<Trajectory>& planned,
                                     const PlannedScene* given = nullptr);

// EC of every valid EPDMS row, in an order that does not depend on which thread scored what; fills
// the rows' values.
void add_extended_comfort(std::vector<SceneRow>& rows);

// A distributed evaluation's plans: each rank plans a contiguous share of `tokens` (a log's
// consecutive frames stay together, so the sgdrive agent reuses their images), and rank 0 gathers
// every plan and the agent's counters, summed, into `counters`. The other ranks get nothing.
std::optional<std::vector<PlannedScene>> plans_of_every_rank(const Dataset& data, const std::vector<std::string>& tokens,
                                                             const Agent& agent, int threads,
                                                             std::map<std::string, double>& counters);

struct BenchmarkResult {
  std::vector<std::vector<SceneRow>> rows;        // per metric, per token (EC filled in)
  std::vector<std::optional<Trajectory>> plans;   // per token: what was scored
  std::map<std::string, double> agent_counters;
  double seconds = 0;
};

// Every scene of `tokens` under every metric; nullopt on the ranks other than 0 of a job.
std::optional<BenchmarkResult> run_benchmark(const Dataset& data, const std::vector<std::string>& tokens,
                                             const Agent& agent, const std::vector<Metric>& metrics, int threads);

}  // namespace sgdrive
