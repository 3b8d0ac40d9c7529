// The demo's report (OUT/report.md and OUT/figures/): the score tables first, the ablations when
// run, the stage-1 heads against their baselines, the training curves (smoothed, captioned) and
// bird's-eye figures of test scenes with every learned agent's plan.
#pragma once

#include <string>
#include <vector>

#include "evaluation/agent_factory.h"
#include "pipeline/ablations.h"
#include "train/stage1_train.h"

namespace sgdrive {

// The agents of the comparison, in table order: the name in the tables and figures, the
// `evaluate --agent` and its run folder (empty: none).
struct DemoAgent {
  std::string label, agent, checkpoint;
  AgentOptions options;
};

// The evaluation output of an agent: OUT/eval/<label>.csv, which becomes <label>-<metric>.csv.
std::string eval_path(const std::string& out, const std::string& label);

// Writes OUT/report.md from the demo's runs (OUT/runs/), evaluations (OUT/eval/) and `figures` test
// scenes drawn with each agent's plan.
void write_report(const std::string& out, const std::string& data_path, const std::vector<DemoAgent>& agents,
                  const WorldTrainReport& world, const std::vector<AblationResult>& ablations, int figures);

}  // namespace sgdrive
