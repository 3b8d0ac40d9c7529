// Logging goes through spdlog (to stderr); this sets the format and level once per process.
#pragma once

#include <spdlog/spdlog.h>

namespace sgdrive {

void init_logging(bool verbose);

}  // namespace sgdrive
