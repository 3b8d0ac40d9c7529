// The `sgdrive` subcommands; each file under cli/ registers one.
#pragma once

#include <CLI/CLI.hpp>

#include <memory>
#include <string>

#include "evaluation/agent_factory.h"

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

// The --noise and --text-decoding options of the learned agents (evaluation/agent_factory.h), for
// evaluate and plan.
void add_agent_options(CLI::App& cmd, AgentOptions& options);

}  // namespace sgdrive::cli
