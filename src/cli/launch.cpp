// sgdrive launch: the ranks of one node of a distributed job (common/launcher.h), as torchrun
// starts them: `sgdrive launch --nproc 2 -- train planner ...`.
#include <unistd.h>

#include <climits>
#include <set>

#include "cli/commands.h"
#include "common/error.h"
#include "common/launcher.h"
#include "common/rank_environment.h"

namespace sgdrive::cli {
namespace {

std::string this_program() {
  char path[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", path, sizeof(path) - 1);
  require(n > 0, "launch: cannot find this program's path");
  return std::string(path, size_t(n));
}

}  // namespace

void require_distributable(const CLI::App& app) {
  const RankEnvironment env = rank_environment();
  if (!env.distributed()) return;
  std::string command;
  for (const CLI::App* sub = &app; !sub->get_subcommands().empty();) {
    sub = sub->get_subcommands().front();
    command += (command.empty() ? "" : " ") + sub->get_name();
  }
  const std::set<std::string> ranked = {"train ego-mlp", "train world", "train planner", "train rft", "evaluate"};
  require(ranked.count(command) > 0,
          "`sgdrive {}` does not run as a rank of a distributed job (WORLD_SIZE={}); these do: train ego-mlp, "
          "train world, train planner, train rft, evaluate",
          command, env.world_size);
}

void add_launch(CLI::App& app) {
  struct Request {
    LaunchOptions options;
    std::vector<std::string> command;
  };
  auto request = std::make_shared<Request>();
  CLI::App* cmd = app.add_subcommand(
      "launch",
      "Run an sgdrive command as a distributed job on this node, as torchrun would: N ranks, each with RANK, "
      "WORLD_SIZE, LOCAL_RANK, LOCAL_WORLD_SIZE, MASTER_ADDR and MASTER_PORT set. Rendezvous is c10d's TCPStore "
      "on rank 0's host, collectives run on Gloo. When a rank fails, the others are stopped and the job exits "
      "non-zero naming it. Example: sgdrive launch --nproc 2 -- train planner --world W --data D --out P");
  LaunchOptions& o = request->options;
  cmd->add_option("--nproc", o.nproc, "Ranks on this node (torchrun's --nproc-per-node)")->capture_default_str();
  cmd->add_option("--nnodes", o.nnodes, "Nodes in the job; run the same command on each with its --node-rank")
      ->capture_default_str();
  cmd->add_option("--node-rank", o.node_rank, "This node's index in [0, nnodes)")->capture_default_str();
  cmd->add_option("--master-addr", o.master_addr, "Rank 0's host (node 0)")->capture_default_str();
  cmd->add_option("--master-port", o.master_port, "The rendezvous port on that host")->capture_default_str();
  cmd->add_option("--grace", o.grace_s, "Seconds the other ranks get to stop after one failed, before SIGKILL")
      ->capture_default_str();
  cmd->add_option("command", request->command, "The sgdrive command and its options, after --")->required();
  cmd->callback([request] {
    std::vector<std::string> argv = {this_program()};
    argv.insert(argv.end(), request->command.begin(), request->command.end());
    const LaunchResult result = launch_ranks(request->options, argv);
    if (result.exit_code) fail("launch: {}; the job failed", result.failure);
  });
}

}  // namespace sgdrive::cli
