// The `sgdrive` subcommands; each file under cli/ registers one.
#pragma once

#include <CLI/CLI.hpp>

namespace sgdrive::cli {

void add_generate(CLI::App& app);
void add_info(CLI::App& app);
void add_viz(CLI::App& app);
void add_demo(CLI::App& app);
void add_evaluate(CLI::App& app);
void add_tokenize(CLI::App& app);
void add_train(CLI::App& app);
void add_bench(CLI::App& app);

// Shared by generate and demo: prints what was generated.
struct GenerateRequest {
  std::string preset = "tiny";
  std::string out;
  int64_t seed = -1;  // -1: the preset's seed
  int threads = 0;
};
void run_generate(const GenerateRequest& request);
void print_dataset_info(const std::string& path);

}  // namespace sgdrive::cli
