// sgdrive plan: one scene → the agent's trajectory as JSON (8 poses at 0.5 s in the current ego
// frame, docs/reference/navsim.md §1), for scripts and for looking at a single prediction.
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "metrics/metric_cache.h"
#include "scene/dataset.h"

namespace sgdrive::cli {
namespace {

struct PlanRequest {
  std::string data, token, agent = "sgdrive", checkpoint;
  AgentOptions agent_options;
};

void run_plan(const PlanRequest& request) {
  const std::unique_ptr<Agent> agent = make_agent(request.agent, request.checkpoint, request.agent_options);
  const Dataset data(request.data);
  const Scene scene = data.scene(request.token, agent->sensors());
  const MetricCache cache = agent->privileged() ? build_metric_cache(scene, NavsimVersion::v1) : MetricCache{};
  const Trajectory trajectory = plan_scene(*agent, scene, cache);
  nlohmann::json poses = nlohmann::json::array();
  for (const SE2& p : trajectory.poses) poses.push_back({{"x", p.x}, {"y", p.y}, {"heading", p.heading}});
  const nlohmann::json out = {{"token", request.token},
                              {"agent", agent->name()},
                              {"interval_s", trajectory.interval_s},
                              {"poses", poses}};
  fmt::print("{}\n", out.dump(2));
}

}  // namespace

void add_plan(CLI::App& app) {
  auto request = std::make_shared<PlanRequest>();
  CLI::App* cmd = app.add_subcommand("plan", "One scene -> the agent's trajectory as JSON (8 poses at 0.5 s, current "
                                             "ego frame: x forward, y left, heading in radians)");
  cmd->add_option("--data", request->data, "Data set file")->required();
  cmd->add_option("--token", request->token, "Scene token")->required();
  cmd->add_option("--agent", request->agent, "human | pdm_closed | constant_velocity | ego_mlp | sgdrive")
      ->capture_default_str();
  cmd->add_option("--checkpoint", request->checkpoint, "Run folder of a learned agent (sgdrive: the planner run)");
  add_agent_options(*cmd, request->agent_options);
  cmd->callback([request] { run_plan(*request); });
}

}  // namespace sgdrive::cli
