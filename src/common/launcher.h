// `sgdrive launch`: torchrun's job, without Python. Starts the ranks of one node of a
// distributed job with torchrun's variables (common/rank_environment.h), waits for them, and fails
// the job as soon as one rank fails.
#pragma once

#include <string>
#include <vector>

namespace sgdrive {

struct LaunchOptions {
  int nproc = 1;                          // ranks on this node (torchrun --nproc-per-node)
  int nnodes = 1;                         // nodes in the job
  int node_rank = 0;                      // this node: its ranks are node_rank · nproc .. + nproc - 1
  std::string master_addr = "127.0.0.1";  // rank 0's host: the TCPStore of the rendezvous
  int master_port = 29500;
  double grace_s = 10;  // after a rank fails, the others get SIGTERM, then SIGKILL after this
};

struct LaunchResult {
  int exit_code = 0;    // 0 when every rank exited 0
  std::string failure;  // the first failure: "rank R (pid P) exited with status S" or "... killed by signal"
};

// Runs `command` (argv[0] is the program) once per local rank and waits for every rank.
LaunchResult launch_ranks(const LaunchOptions& options, const std::vector<std::string>& command);

}  // namespace sgdrive
