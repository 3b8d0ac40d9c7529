// The paper's ablations (docs/reference/sgdrive.md §11) as the bench demo runs them: each switch retrains what it
// changes from the demo's own runs — stage 1 too for mask_mode, stage 2 alone for the planner's
// switches — and the result is scored like the stage-2 agent (the paper's ablations are imitation
// results, before RL).
#pragma once

#include <string>
#include <vector>

namespace sgdrive {

struct AblationInputs {
  std::string out;          // the demo folder: runs go to OUT/runs/ablations/<label>/, scores to OUT/eval/
  std::string data;
  std::string world_run;    // the demo's stage-1 run
  std::string planner_run;  // the demo's stage-2 run (its stage2.json is what the switches patch)
  int threads = 0;
};

struct AblationResult {
  std::string label;     // e.g. "mask_mode=causal"
  std::string eval_csv;  // `sgdrive evaluate --out` of the ablated agent (…-pdms.csv, …-epdms.csv)
};

// Runs every ablation (a finished one is kept, a stopped one continues) and evaluates it on the
// test split with PDMS and EPDMS.
std::vector<AblationResult> run_ablations(const AblationInputs& inputs);

}  // namespace sgdrive
