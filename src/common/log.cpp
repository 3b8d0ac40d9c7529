#include "common/log.h"

#include <spdlog/sinks/stdout_color_sinks.h>

#include "common/rank_environment.h"

namespace sgdrive {

void init_logging(bool verbose) {
  auto logger = spdlog::stderr_color_mt("sgdrive");
  // In a distributed job every rank logs to the same terminal: each line names its rank.
  const RankEnvironment env = rank_environment();
  const std::string rank = env.distributed() ? fmt::format("[rank {}] ", env.rank) : "";
  logger->set_pattern("[%H:%M:%S] " + rank + "%^%l%$ %v");
  logger->set_level(verbose ? spdlog::level::debug : spdlog::level::info);
  spdlog::set_default_logger(logger);
}

}  // namespace sgdrive
