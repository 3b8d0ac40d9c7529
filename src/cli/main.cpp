// sgdrive: SGDrive and its tools — one subcommand per pipeline stage (DESIGN.md).
#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <string_view>

#include "cli/commands.h"
#include "common/error.h"
#include "common/log.h"

namespace {

// The error contract: one line on stderr, of a length fit to read (a value quoted in full could be
// megabytes), exit 1 for bad input and 2 for a bug.
int report(const char* kind, std::string_view message, int code) {
  constexpr size_t kMaxLength = 1000;
  size_t length = std::min(message.size(), kMaxLength);
  while (length < message.size() && (message[length] & 0xC0) == 0x80) --length;  // not inside a UTF-8 character
  std::string line;
  for (char c : message.substr(0, length)) {
    if (c == '\n') line += "\\n";
    else if (c == '\r') line += "\\r";
    else line += c;
  }
  if (length < message.size()) line += fmt::format("... ({} more bytes)", message.size() - length);
  fmt::print(stderr, "{}: {}\n", kind, line);
  return code;
}

}  // namespace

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
    if (e.get_exit_code() == 0) return app.exit(e);  // --help
    return report("error", fmt::format("{} (see --help)", e.what()), 1);
  } catch (const sgdrive::Error& e) {
    return report("error", e.what(), 1);
  } catch (const std::filesystem::filesystem_error& e) {  // a path the user gave: unwritable, a file not a folder
    return report("error", e.what(), 1);
  } catch (const std::exception& e) {
    return report("error: internal", e.what(), 2);
  }
  return 0;
}
