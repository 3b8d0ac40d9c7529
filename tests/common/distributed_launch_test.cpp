// The torchrun environment a distributed job reads (common/rank_environment.h) and the launcher
// that sets it (common/launcher.h), with /bin/sh standing in for the ranks.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "common/error.h"
#include "common/launcher.h"
#include "common/rank_environment.h"

using namespace sgdrive;
namespace fs = std::filesystem;

namespace {

EnvLookup lookup_in(const std::map<std::string, std::string>& env) {
  return [env](const std::string& name) -> std::optional<std::string> {
    const auto it = env.find(name);
    return it == env.end() ? std::nullopt : std::optional<std::string>(it->second);
  };
}

std::string read_all(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST(RankEnvironment, WithoutWorldSizeIsOneRank) {
  const RankEnvironment env = rank_environment(lookup_in({{"RANK", "3"}}));
  EXPECT_EQ(env.world_size, 1);
  EXPECT_EQ(env.rank, 0);
  EXPECT_FALSE(env.distributed());
}

TEST(RankEnvironment, ReadsTorchrunsVariables) {
  const RankEnvironment env = rank_environment(lookup_in({{"WORLD_SIZE", "8"},
                                                          {"RANK", "5"},
                                                          {"LOCAL_RANK", "1"},
                                                          {"LOCAL_WORLD_SIZE", "4"},
                                                          {"MASTER_ADDR", "node0"},
                                                          {"MASTER_PORT", "29400"}}));
  EXPECT_EQ(env.world_size, 8);
  EXPECT_EQ(env.rank, 5);
  EXPECT_EQ(env.local_rank, 1);
  EXPECT_EQ(env.local_world_size, 4);
  EXPECT_EQ(env.master_addr, "node0");
  EXPECT_EQ(env.master_port, 29400);
  EXPECT_TRUE(env.distributed());
  // One node: the local variables default to the global ones.
  const RankEnvironment one_node = rank_environment(
      lookup_in({{"WORLD_SIZE", "2"}, {"RANK", "1"}, {"MASTER_ADDR", "127.0.0.1"}, {"MASTER_PORT", "1"}}));
  EXPECT_EQ(one_node.local_rank, 1);
  EXPECT_EQ(one_node.local_world_size, 2);
}

TEST(RankEnvironment, BadValuesNameTheVariable) {
  const std::map<std::string, std::string> good = {
      {"WORLD_SIZE", "2"}, {"RANK", "1"}, {"MASTER_ADDR", "h"}, {"MASTER_PORT", "29500"}};
  auto message = [&](const std::string& name, const std::optional<std::string>& value) {
    std::map<std::string, std::string> env = good;
    if (value)
      env[name] = *value;
    else
      env.erase(name);
    try {
      rank_environment(lookup_in(env));
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("RANK", "2").find("RANK='2'"), std::string::npos);  // past WORLD_SIZE - 1
  EXPECT_NE(message("RANK", std::nullopt).find("RANK is not set"), std::string::npos);
  EXPECT_NE(message("WORLD_SIZE", "two").find("WORLD_SIZE='two'"), std::string::npos);
  EXPECT_NE(message("MASTER_PORT", "70000").find("MASTER_PORT='70000'"), std::string::npos);
  EXPECT_NE(message("MASTER_PORT", "12x").find("MASTER_PORT='12x'"), std::string::npos);
  EXPECT_NE(message("MASTER_ADDR", std::nullopt).find("MASTER_ADDR is not set"), std::string::npos);
  EXPECT_NE(message("LOCAL_RANK", "5").find("LOCAL_RANK='5'"), std::string::npos);
  EXPECT_NE(message("SGDRIVE_DIST_TIMEOUT", "soon").find("SGDRIVE_DIST_TIMEOUT='soon'"), std::string::npos);
  EXPECT_NE(message("SGDRIVE_DIST_TIMEOUT", "0").find("expected seconds"), std::string::npos);
  std::map<std::string, std::string> timed = good;
  timed["SGDRIVE_DIST_TIMEOUT"] = "2.5";
  EXPECT_EQ(rank_environment(lookup_in(timed)).timeout_s, 2.5);
  EXPECT_EQ(rank_environment(lookup_in(good)).timeout_s, 1800);
}

TEST(Launcher, EveryRankGetsItsEnvironment) {
  const fs::path dir = fs::temp_directory_path() / ("sgdrive-launch-" + std::to_string(getpid()));
  fs::create_directories(dir);
  LaunchOptions o;
  o.nproc = 3;
  o.nnodes = 2;
  o.node_rank = 1;
  o.master_addr = "10.0.0.1";
  o.master_port = 23456;
  const std::string script = "echo $RANK $WORLD_SIZE $LOCAL_RANK $LOCAL_WORLD_SIZE $MASTER_ADDR $MASTER_PORT > " +
                             dir.string() + "/rank-$RANK";
  const LaunchResult r = launch_ranks(o, {"/bin/sh", "-c", script});
  EXPECT_EQ(r.exit_code, 0) << r.failure;
  for (int local = 0; local < 3; ++local) {
    const int rank = 3 + local;  // node 1 of 2, 3 ranks per node
    EXPECT_EQ(read_all(dir / ("rank-" + std::to_string(rank))), fmt::format("{} 6 {} 3 10.0.0.1 23456\n", rank, local));
  }
  fs::remove_all(dir);
}

TEST(Launcher, AFailedRankStopsTheOthersAndIsNamed) {
  LaunchOptions o;
  o.nproc = 2;
  o.grace_s = 1;
  // Rank 1 fails at once; rank 0 would run for a minute and ignores SIGTERM (an ignored signal stays
  // ignored across exec), so SIGKILL ends it.
  const auto start = std::chrono::steady_clock::now();
  const LaunchResult r = launch_ranks(o, {"/bin/sh", "-c", "if [ $RANK = 1 ]; then exit 3; fi; trap '' TERM; exec sleep 60"});
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.failure.find("rank 1"), std::string::npos) << r.failure;
  EXPECT_NE(r.failure.find("exited with status 3"), std::string::npos) << r.failure;
  EXPECT_LT(seconds, 30);
  // A program that does not exist: its rank exits 127 and is named.
  const LaunchResult missing = launch_ranks(o, {"/nonexistent/program"});
  EXPECT_EQ(missing.exit_code, 127);
  EXPECT_THROW(launch_ranks(o, {}), Error);
  o.node_rank = 1;
  EXPECT_THROW(launch_ranks(o, {"/bin/true"}), Error);  // node 1 of a one-node job
}
