#include "common/log.h"

#include <spdlog/sinks/stdout_color_sinks.h>

namespace sgdrive {

void init_logging(bool verbose) {
  auto logger = spdlog::stderr_color_mt("sgdrive");
  logger->set_pattern("[%H:%M:%S] %^%l%$ %v");
  logger->set_level(verbose ? spdlog::level::debug : spdlog::level::info);
  spdlog::set_default_logger(logger);
}

}  // namespace sgdrive
