#include "common/launcher.h"

#include <fmt/format.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <map>
#include <thread>

#include "common/error.h"

namespace sgdrive {
namespace {

// In the child: torchrun's variables, then the program. Only async-signal-safe calls would be
// strictly right after fork(); setenv and execvp are what every launcher does here in practice.
[[noreturn]] void exec_rank(const LaunchOptions& o, int local_rank, const std::vector<std::string>& command) {
  const int rank = o.node_rank * o.nproc + local_rank;
  const std::map<std::string, std::string> env = {{"RANK", std::to_string(rank)},
                                                  {"WORLD_SIZE", std::to_string(o.nproc * o.nnodes)},
                                                  {"LOCAL_RANK", std::to_string(local_rank)},
                                                  {"LOCAL_WORLD_SIZE", std::to_string(o.nproc)},
                                                  {"GROUP_RANK", std::to_string(o.node_rank)},
                                                  {"MASTER_ADDR", o.master_addr},
                                                  {"MASTER_PORT", std::to_string(o.master_port)}};
  for (const auto& [name, value] : env) setenv(name.c_str(), value.c_str(), 1);
  std::vector<char*> argv;
  for (const std::string& a : command) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  execvp(argv[0], argv.data());
  fmt::print(stderr, "launch: rank {}: cannot run {}: {}\n", rank, command[0], std::strerror(errno));
  _exit(127);
}

std::string describe(int rank, pid_t pid, int status) {
  if (WIFSIGNALED(status))
    return fmt::format("rank {} (pid {}) was killed by signal {} ({})", rank, pid, WTERMSIG(status),
                       strsignal(WTERMSIG(status)));
  return fmt::format("rank {} (pid {}) exited with status {}", rank, pid, WEXITSTATUS(status));
}

}  // namespace

LaunchResult launch_ranks(const LaunchOptions& o, const std::vector<std::string>& command) {
  require(!command.empty(), "launch: no command to run (put it after --)");
  require(o.nproc >= 1 && o.nnodes >= 1, "launch: --nproc and --nnodes must be at least 1");
  require(o.node_rank >= 0 && o.node_rank < o.nnodes, "launch: --node-rank {} must lie in [0, {})", o.node_rank,
          o.nnodes);
  require(o.master_port >= 1 && o.master_port <= 65535, "launch: --master-port {} must lie in [1, 65535]",
          o.master_port);
  std::map<pid_t, int> running;  // pid → global rank
  for (int local = 0; local < o.nproc; ++local) {
    const pid_t pid = fork();
    require(pid >= 0, "launch: fork failed: {}", std::strerror(errno));
    if (pid == 0) exec_rank(o, local, command);
    running[pid] = o.node_rank * o.nproc + local;
    fmt::print(stderr, "launch: rank {} is pid {}\n", running[pid], pid);
  }
  LaunchResult result;
  auto deadline = std::chrono::steady_clock::time_point::max();
  while (!running.empty()) {
    int status = 0;
    const pid_t pid = waitpid(-1, &status, result.exit_code ? WNOHANG : 0);
    if (pid > 0) {
      const int rank = running[pid];
      running.erase(pid);
      const bool failed = !(WIFEXITED(status) && WEXITSTATUS(status) == 0);
      if (failed && !result.exit_code) {
        result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        result.failure = describe(rank, pid, status);
        for (const auto& [other, _] : running) kill(other, SIGTERM);
        deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<int64_t>(o.grace_s * 1000));
      }
      continue;
    }
    if (pid < 0 && errno != EINTR) break;
    // A rank failed: poll the others until the grace period ends, then kill what is left.
    if (std::chrono::steady_clock::now() >= deadline) {
      for (const auto& [other, _] : running) kill(other, SIGKILL);
      deadline = std::chrono::steady_clock::time_point::max();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return result;
}

}  // namespace sgdrive
