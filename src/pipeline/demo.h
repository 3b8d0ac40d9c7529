// sgdrive demo, the main job on the embedded default data: generate the synthetic data set → train
// the ego-status MLP → SGDrive stage 1 (world) → cache the query states → stage 2 (planner) →
// stage 3 (RL) → evaluate every agent on the test split with PDMS and EPDMS → the report
// (pipeline/demo_report.h). Every step keeps its output in OUT/, and a rerun continues where one
// stopped.
#pragma once

#include <string>

namespace sgdrive {

struct DemoRequest {
  std::string out = "out/demo";
  std::string preset = "tiny";  // demo preset: tiny (≤ 15 min on 2 cores) or bench (the README's figures)
  std::string data;             // an existing data set instead of the preset's generated one
  std::string config;           // an SGDrive run config (configs/sgdrive/ name or file) instead of the preset's
  int threads = 0;
  int figures = 3;
  bool ablations = false;       // run the §11 ablations (always with the bench preset)
};

void run_demo(const DemoRequest& request);

}  // namespace sgdrive
