// What an evaluation writes (docs/reference/navsim.md §6, §7): one CSV row per scene with NAVSIM's
// columns and the summary of their means, and NAVSIM's leaderboard submission of the plans.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "evaluation/benchmark.h"
#include "metrics/scorer.h"
#include "navsim/submission.h"

namespace sgdrive {

// The metric's score columns in NAVSIM's order, after token and valid: v1.1's (§7), or v2's
// PDMResults fields with the runner's two_frame_extended_comfort and score (§6).
const std::vector<std::string>& metric_columns(Metric metric);
std::vector<double> pdms_values(const ProposalScore& proposal);
std::vector<double> epdms_values(const EpdmsProposal& proposal);

// token,valid,<columns>,pdm_reference: True / False, NaN cells and invalid rows' cells empty (as
// pandas writes them).
std::string results_csv(const std::vector<SceneRow>& rows, Metric metric);

// The means of the valid rows' columns, NaN cells skipped (NAVSIM's mean(skipna=True)); null where
// no row has a value. With "scenes", "valid", "scenes_without_reference" (EP then uses its ≤ 5 m
// branch: a warning in "warnings") and the agent's counters.
nlohmann::json results_summary(const std::vector<SceneRow>& rows, Metric metric,
                               const std::map<std::string, double>& agent_counters);

// "results.csv" -> "results.json", beside it.
std::string summary_path(const std::string& csv_path);
// Where one metric's CSV goes when several are asked for: OUT.csv -> OUT-<metric>.csv.
std::string metric_out_path(const std::string& out, const std::string& metric);

// The plans as NAVSIM's submission (scenes without a plan left out, as NAVSIM's script leaves out
// tokens whose agent raised).
Submission plans_submission(const std::vector<std::string>& tokens, const std::vector<std::optional<Trajectory>>& plans,
                            const SubmissionTeam& team, SubmissionLayout layout);

}  // namespace sgdrive
