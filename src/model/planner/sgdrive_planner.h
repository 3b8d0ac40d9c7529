// SGDrive's DiT diffusion planner (docs/reference/sgdrive.md §8): the encoders of §8.2 around the LightningDiT
// stack, trained with the ε-prediction loss (§7 stage 2) and sampled with DDIM (§8.4) from
// Gaussian noise or from the learned prior (§11 init_mode).
//
//   SGDrivePlanner planner(load_planner_config("small"));
//   PlannerLoss l = planner->loss(inputs, future_normalized);          // stage 2
//   torch::Tensor trajectory = planner->sample(inputs, generator);      // [B, 8, 3], normalised
#pragma once

#include <torch/torch.h>

#include <vector>

#include "model/planner/diffusion.h"
#include "model/planner/dit.h"
#include "model/planner/planner_config.h"
#include "model/world_model/world_queries.h"

namespace sgdrive::planner {

// §8.1: the conditioning of one batch. `states` needs every group of the config's
// condition_groups ([B, tokens, cond_dim]); the others may be undefined and are never read.
struct PlannerInputs {
  world_model::QueryStates states;
  torch::Tensor status;   // [B, status_dim] (§2.3)
  torch::Tensor history;  // [B, history_dim] (§2.4)
};

// What every denoising call of a sample reads and no step changes (§10 step 5): computed once
// from the conditioning by SGDrivePlanner::context, reused by every DDIM step.
struct PlannerContext {
  torch::Tensor history_feature;       // [B, W] his_traj_encoder(h)
  torch::Tensor condition_mean;        // [B, W] mean over the condition tokens of E
  torch::Tensor ego_feature;           // [B, W] ego_status_encoder(s) = c_ego
  std::vector<CrossKeysValues> cross;  // per cross-attention block, over its key groups' tokens of E
  int64_t batch() const { return ego_feature.size(0); }
};

struct PlannerLoss {
  torch::Tensor total;    // epsilon + prior_loss_weight · prior
  torch::Tensor epsilon;  // §7 stage 2: mean over (B, 8, 3) of (ε − ε̂)²
  torch::Tensor prior;    // learned_prior only: mean L1 of the prior to the GT; undefined otherwise
};

class SGDrivePlannerImpl : public torch::nn::Module {
 public:
  explicit SGDrivePlannerImpl(const PlannerConfig& config);

  PlannerContext context(const PlannerInputs& inputs);
  // ε̂ [B, poses, 3] of noisy normalised actions [B, poses, 3] at timesteps t [B] (§8.3b).
  torch::Tensor forward(const torch::Tensor& noisy_actions, const torch::Tensor& t, const PlannerContext& context);
  // learned_prior: Linear(2W → poses·3)(concat[mean(E), his_traj_encoder(h)]), a normalised trajectory.
  torch::Tensor learned_prior(const PlannerContext& context);

  // §7 stage 2 with t ~ U{0, …, T−1} and ε ~ N(0, I) from torch's default generator (which a
  // checkpoint restores); future_normalized [B, poses, 3] is A0 (§2.6).
  PlannerLoss loss(const PlannerInputs& inputs, const torch::Tensor& future_normalized, const BatchRows& rows = {});

  // The DDIM chain from A_T ~ N(0, I) over ddim_timesteps (gaussian), or from the learned prior
  // noised to t_trunc over truncated_timesteps (learned_prior); no gradient.
  DdimChain sample_chain(const PlannerContext& context, const SamplerOptions& options, at::Generator generator);
  // Normalised trajectories [B, poses, 3] in [−1, 1], with the config's eta.
  torch::Tensor sample(const PlannerInputs& inputs, at::Generator generator);

  const PlannerConfig config;
  const DiffusionSchedule schedule;
  torch::nn::Linear feature_encoder{nullptr};                       // cond_dim → W, per token
  torch::nn::Sequential his_traj_encoder{nullptr}, ego_status_encoder{nullptr};
  torch::nn::Linear action_proj{nullptr};                           // per waypoint 3 → W
  torch::nn::Sequential action_mlp{nullptr};                        // 2W → W → W
  torch::Tensor position_embedding;                                 // [poses, W], N(0, 0.02)
  torch::nn::Linear fusion_projector{nullptr};                      // 3W → W
  TimestepEmbedder t_embedder{nullptr};
  torch::nn::ModuleList blocks{nullptr};                            // DitBlock; odd ones cross-attention
  FinalLayer final_layer{nullptr};
  torch::nn::Sequential action_decoder{nullptr};                    // output_dim → mlp_hidden → 3
  torch::nn::Linear prior_projection{nullptr};                      // learned_prior only

 private:
  torch::Tensor action_features(const torch::Tensor& noisy_actions, const torch::Tensor& t);
  void check_inputs(const PlannerInputs& inputs) const;
};
TORCH_MODULE(SGDrivePlanner);

}  // namespace sgdrive::planner
