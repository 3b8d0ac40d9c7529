#include "evaluation/agent_factory.h"

#include "agents/simple_agents.h"
#include "agents/trajectory_file_agent.h"
#include "common/error.h"
#include "learned_agents/ego_mlp_agent.h"
#include "learned_agents/sgdrive_agent.h"

namespace sgdrive {

std::unique_ptr<Agent> make_agent(const std::string& name, const std::string& checkpoint, const AgentOptions& options) {
  require(options.noise == "per-scene" || name == "sgdrive", "--noise: only the sgdrive agent samples");
  require(options.text_decoding == "free" || name == "sgdrive_text", "--text-decoding: only the sgdrive_text agent decodes text");
  if (name == "ego_mlp") {
    require(!checkpoint.empty(), "--agent ego_mlp needs --checkpoint RUN (from `sgdrive train ego-mlp`)");
    return load_ego_mlp_agent(checkpoint);
  }
  if (name == "sgdrive") {
    require(!checkpoint.empty(), "--agent sgdrive needs --checkpoint RUN2 (from `sgdrive train planner`)");
    return load_sgdrive_agent(checkpoint, parse_noise_seed(options.noise));
  }
  if (name == "sgdrive_text") {
    require(!checkpoint.empty(), "--agent sgdrive_text needs --checkpoint RUN (from `sgdrive train world`)");
    return load_sgdrive_text_agent(checkpoint, parse_text_decoding(options.text_decoding));
  }
  require(checkpoint.empty(), "--checkpoint: agent '{}' has no checkpoint", name);
  return make_simple_agent(name);
}

std::unique_ptr<Agent> make_evaluated_agent(const std::string& name, const std::string& checkpoint,
                                            const AgentOptions& options, const std::string& trajectories) {
  if (name != "trajectories") {
    require(trajectories.empty(), "--trajectories '{}': only with --agent trajectories", trajectories);
    return make_agent(name, checkpoint, options);
  }
  require(!trajectories.empty(), "--agent trajectories needs --trajectories FILE (.json or .csv)");
  require(checkpoint.empty(), "--checkpoint: agent 'trajectories' has no checkpoint");
  return std::make_unique<TrajectoryFileAgent>(trajectories);
}

}  // namespace sgdrive
