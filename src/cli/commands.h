// The `sgdrive` subcommands; each file under cli/ registers one.
#pragma once

#include <CLI/CLI.hpp>

#include <memory>
#include <string>

#include "agents/agent.h"
#include "navsim/submission.h"

namespace sgdrive::cli {

void add_generate(CLI::App& app);
void add_export_navsim(CLI::App& app);
void add_export_model(CLI::App& app);
void add_import_navsim(CLI::App& app);
void add_info(CLI::App& app);
void add_viz(CLI::App& app);
void add_demo(CLI::App& app);
void add_evaluate(CLI::App& app);
void add_tokenize(CLI::App& app);
void add_train(CLI::App& app);
void add_bench(CLI::App& app);
void add_chat(CLI::App& app);
void add_plan(CLI::App& app);
void add_launch(CLI::App& app);
// In a distributed job (torchrun's variables set), an Error unless the chosen command runs as one
// of its ranks (train ego-mlp | world | planner | rft, evaluate): the others would each write the
// same outputs.
void require_distributable(const CLI::App& app);

// Shared by generate and demo: prints what was generated.
struct GenerateRequest {
  std::string preset = "tiny";
  std::string out;
  int64_t seed = -1;  // -1: the preset's seed
  int threads = 0;
};
void run_generate(const GenerateRequest& request);
void print_dataset_info(const std::string& path);

// Shared by evaluate, plan and demo: an agent by name (human, constant_velocity, pdm_closed,
// ego_mlp, sgdrive), learned ones from their run folder.
// How the learned agents decode (train/sgdrive_agent.h): the sgdrive agent's noise seed and the
// text agent's decoding.
struct AgentOptions {
  std::string noise = "per-scene";   // per-scene | per-log
  std::string text_decoding = "free";  // free | constrained
};
// The --noise and --text-decoding options, for evaluate and plan.
void add_agent_options(CLI::App& cmd, AgentOptions& options);
std::unique_ptr<Agent> make_agent(const std::string& name, const std::string& checkpoint,
                                  const AgentOptions& options = {});

struct EvaluateRequest {
  std::string data;
  std::string split = "test";
  std::string agent;
  std::string checkpoint;  // the run of a learned agent
  AgentOptions agent_options;
  std::vector<std::string> metrics = {"pdms"};  // pdms, epdms or both: the agent plans once
  std::string out;         // per-scene CSV; the summary JSON goes beside it
  int threads = 0;
  std::string trajectories;  // --agent trajectories: the user's file (trajectory_file_agent.h)
  std::string submission;    // also write NAVSIM's submission pickle here (navsim/submission.h)
  std::string submission_layout;  // "v1.1" or "v2"; empty: v1.1 when scoring PDMS alone, else v2
  SubmissionTeam team;
};
void run_evaluate(const EvaluateRequest& request);
// Where one metric's CSV goes when several are asked for: OUT.csv -> OUT-<metric>.csv.
std::string metric_out_path(const std::string& out, const std::string& metric);

}  // namespace sgdrive::cli
