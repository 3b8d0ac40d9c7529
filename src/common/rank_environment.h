// Where this process stands in a distributed job, read from the variables torchrun sets (and
// `sgdrive launch` sets the same way): RANK, WORLD_SIZE, LOCAL_RANK, LOCAL_WORLD_SIZE, MASTER_ADDR,
// MASTER_PORT. Torch-free, so the launcher and the CLI use it without libtorch.
#pragma once

#include <functional>
#include <optional>
#include <string>

namespace sgdrive {

struct RankEnvironment {
  int rank = 0, world_size = 1;
  int local_rank = 0, local_world_size = 1;
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;  // torchrun's default
  double timeout_s = 1800;  // of every collective: SGDRIVE_DIST_TIMEOUT, default torch's

  bool distributed() const { return world_size > 1; }
};

// Looks a variable up; the process environment by default, a map in tests.
using EnvLookup = std::function<std::optional<std::string>(const std::string& name)>;
std::optional<std::string> process_env(const std::string& name);

// Without WORLD_SIZE: one rank. With it, RANK, MASTER_ADDR and MASTER_PORT are required too
// (LOCAL_RANK / LOCAL_WORLD_SIZE default to RANK / WORLD_SIZE, one node), and SGDRIVE_DIST_TIMEOUT
// (seconds) is read. A malformed or inconsistent value is an Error naming the variable.
RankEnvironment rank_environment(const EnvLookup& lookup = process_env);

}  // namespace sgdrive
