// Sizes and switches of SGDrive's DiT diffusion planner (docs/reference/sgdrive.md §8, §11): the encoders, the
// LightningDiT stack, the diffusion schedule and sampler, and which world-query groups condition
// it. Torch-free, so the CLI can read and print it.
//
// Presets in configs/planner/<name>.json: `small` (the paper's, §8.2), `large` (§8.3, last
// bullet) and `tiny` (the 2-core demo: 4 blocks, cond_dim 256 = the tiny VLM's width).
#pragma once

#include <string>
#include <vector>

#include "common/config.h"
#include "model/world_model/world_model_config.h"

namespace sgdrive::planner {

// §8.4 / §11 init_mode. gaussian: A_T ~ N(0, I) (the code). learned_prior: the paper's text — a
// linear projection of mean(E) and the history features gives a normalised 8×3 trajectory, which
// is noised to t_trunc and denoised over the DDIM steps below t_trunc.
enum class InitMode { kGaussian, kLearnedPrior };

struct PlannerConfig {
  std::string name;
  // §8.2 / §8.3 widths.
  int width = 384;        // DiT width = heads × head dim
  int heads = 8;
  int layers = 16;        // DiT blocks; even blocks self-attention, odd blocks cross-attention
  int cond_dim = 1536;    // d: width of the cached query states (the VLM's hidden size)
  int status_dim = 8;     // §2.3: command one-hot | velocity | acceleration
  int history_dim = 12;   // §2.4: 4 poses × (x, y, ψ)
  int poses = 8;          // §2.6: 8 waypoints at 0.5 s
  int mlp_hidden = 1024;  // hidden width of the history / ego encoders and the action decoder
  int output_dim = 512;   // final layer's output width
  int timestep_channels = 256;  // §8.3 TimestepEmbed sinusoid
  double rope_theta = 1e4;
  // §8.4 diffusion.
  int diffusion_steps = 100;   // T
  int ddim_steps = 5;
  double eta = 1;              // §11 ddim_eta: 1 stochastic (the agent's default), 0 deterministic
  InitMode init_mode = InitMode::kGaussian;
  int t_trunc = 20;            // [D] start timestep of learned_prior sampling
  // learned_prior only: weight of the prior's L1 to the normalised GT, added to the ε loss (L1, as
  // DiffusionDrive regresses its trajectories; [D]).
  double prior_loss_weight = 1;
  // §11 fusion_mode and planner_condition_groups.
  world_model::FusionMode fusion_mode = world_model::FusionMode::kConcat;
  std::vector<world_model::QueryGroup> condition_groups{world_model::kAllQueryGroups.begin(),
                                                         world_model::kAllQueryGroups.end()};

  int head_dim() const { return width / heads; }
  int cross_layers() const { return layers / 2; }
  // For each cross-attention layer, the condition groups its keys hold, in group order:
  // fusion_key_groups(fusion_mode) restricted to condition_groups.
  std::vector<std::vector<world_model::QueryGroup>> cross_key_groups() const;
};

// Checks the sizes fit together (heads divide width, head dim even for RoPE, layers even, every
// cross-attention layer sees at least one condition group; progressive / dedicated need the 8
// cross-attention layers of §11, so `tiny` is concat-only).
void read_config(ConfigReader& reader, PlannerConfig& config);

// `name_or_path`: a built-in preset (small, large, tiny) or a JSON file.
PlannerConfig load_planner_config(const std::string& name_or_path);
std::vector<std::string> builtin_planner_configs();

}  // namespace sgdrive::planner
