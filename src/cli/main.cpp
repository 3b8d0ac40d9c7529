// sgdrive: SGDrive and its tools — one subcommand per pipeline stage (DESIGN.md).
#include <fmt/format.h>

#include "cli/commands.h"
#include "common/error.h"
#include "common/log.h"

int main(int argc, char** argv) {
  CLI::App app{"sgdrive: SGDrive (world-model VLM planner), the NAVSIM scorer and a synthetic driving world.\n"
               "Run `sgdrive <command> --help` for a command's options."};
  app.require_subcommand(1);
  bool verbose = false;
  app.add_flag("-v,--verbose", verbose, "Debug logging");
  sgdrive::cli::add_bench(app);
  sgdrive::cli::add_chat(app);
  sgdrive::cli::add_demo(app);
  sgdrive::cli::add_evaluate(app);
  sgdrive::cli::add_export_model(app);
  sgdrive::cli::add_export_navsim(app);
  sgdrive::cli::add_generate(app);
  sgdrive::cli::add_import_navsim(app);
  sgdrive::cli::add_info(app);
  sgdrive::cli::add_launch(app);
  sgdrive::cli::add_plan(app);
  sgdrive::cli::add_tokenize(app);
  sgdrive::cli::add_train(app);
  sgdrive::cli::add_viz(app);
  app.parse_complete_callback([&] {
    sgdrive::init_logging(verbose);
    sgdrive::cli::require_distributable(app);
  });
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const sgdrive::Error& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: internal: {}\n", e.what());
    return 2;
  }
  return 0;
}
