// `sgdrive evaluate` as a function: an agent on a split of a data set, every scene scored with the
// metrics asked for (benchmark.h), the per-scene CSV and summary JSON of each (results.h), the
// summary printed, and NAVSIM's leaderboard submission when asked. The demo calls it too.
#pragma once

#include <string>
#include <vector>

#include "evaluation/agent_factory.h"
#include "navsim/submission.h"

namespace sgdrive {

struct EvaluateRequest {
  std::string data;
  std::string split = "test";
  std::string agent;
  std::string checkpoint;  // the run of a learned agent
  AgentOptions agent_options;
  std::vector<std::string> metrics = {"pdms"};  // pdms, epdms or both: the agent plans once
  std::string out;         // per-scene CSV; the summary JSON goes beside it
  int threads = 0;
  std::string trajectories;  // --agent trajectories: the user's file (agents/trajectory_file_agent.h)
  std::string submission;    // also write NAVSIM's submission pickle here (navsim/submission.h)
  std::string submission_layout;  // "v1.1" or "v2"; empty: v1.1 when scoring PDMS alone, else v2
  SubmissionTeam team;
  bool allow_invalid = false;  // write the results even when some scenes could not be scored
};

// Where one metric's results go: `out` itself with one metric, OUT-<metric>.csv with several.
std::string results_path(const EvaluateRequest& request, const std::string& metric);

// Scenes that could not be scored (damaged data, an agent's failure) are an Error naming their
// count and the first reasons, and nothing is written, unless request.allow_invalid: a mean over
// the scenes that happened to work is no score of the split.
void run_evaluate(const EvaluateRequest& request);

}  // namespace sgdrive
